#include "roomcast/common/framing.hpp"

#include <cstring>

namespace roomcast {

std::string_view frameErrorName(FrameError error) {
  switch (error) {
    case FrameError::None:
      return "none";
    case FrameError::TooLarge:
      return "frame too large";
    case FrameError::Truncated:
      return "truncated frame";
    case FrameError::Unparsable:
      return "unparsable envelope";
  }
  return "unknown";
}

bool appendFrame(const roomcast::v1::Envelope& envelope, std::string& out, std::size_t max_bytes) {
  const std::size_t size = envelope.ByteSizeLong();
  if (size > max_bytes || size > 0xffffffffu) return false;
  const std::size_t start = out.size();
  out.resize(start + kFrameHeaderBytes + size);
  auto* p = reinterpret_cast<std::uint8_t*>(out.data() + start);
  p[0] = static_cast<std::uint8_t>(size >> 24);
  p[1] = static_cast<std::uint8_t>(size >> 16);
  p[2] = static_cast<std::uint8_t>(size >> 8);
  p[3] = static_cast<std::uint8_t>(size);
  envelope.SerializeWithCachedSizesToArray(p + kFrameHeaderBytes);
  return true;
}

std::string encodeFrame(const roomcast::v1::Envelope& envelope) {
  std::string out;
  appendFrame(envelope, out, 0xffffffffu);
  return out;
}

FrameDecoder::FrameDecoder(std::size_t max_bytes) : max_bytes_(max_bytes) {}

namespace {
std::size_t readLength(const std::uint8_t* p) {
  return (std::size_t{p[0]} << 24) | (std::size_t{p[1]} << 16) | (std::size_t{p[2]} << 8) |
         std::size_t{p[3]};
}
}  // namespace

bool FrameDecoder::checkHeaders() {
  // Walk every header now buffered; a length over the maximum is an error before any body
  // byte beyond this chunk is kept. Memory is bounded by one frame plus one chunk.
  std::size_t pos = read_pos_;
  while (pos + kFrameHeaderBytes <= buffer_.size()) {
    const std::size_t length = readLength(buffer_.data() + pos);
    if (length > max_bytes_) {
      error_ = FrameError::TooLarge;
      buffer_.clear();
      read_pos_ = 0;
      return false;
    }
    pos += kFrameHeaderBytes + length;
  }
  return true;
}

bool FrameDecoder::feed(std::span<const std::uint8_t> bytes) {
  if (error_ != FrameError::None) return false;
  if (read_pos_ == buffer_.size()) {
    buffer_.clear();
    read_pos_ = 0;
  } else if (read_pos_ > 64 * 1024 && read_pos_ > buffer_.size() / 2) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(read_pos_));
    read_pos_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  return checkHeaders();
}

bool FrameDecoder::feed(std::string_view bytes) {
  return feed(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                            bytes.size()));
}

bool FrameDecoder::setMaxBytes(std::size_t max_bytes) {
  max_bytes_ = max_bytes;
  return error_ == FrameError::None && checkHeaders();
}

FrameDecoder::Status FrameDecoder::next(roomcast::v1::Envelope& out) {
  if (error_ != FrameError::None) return Status::Error;
  if (bufferedBytes() < kFrameHeaderBytes) return Status::NeedMore;
  const std::uint8_t* p = buffer_.data() + read_pos_;
  const std::size_t length = readLength(p);
  if (bufferedBytes() < kFrameHeaderBytes + length) return Status::NeedMore;
  out.Clear();
  if (!out.ParseFromArray(p + kFrameHeaderBytes, static_cast<int>(length))) {
    error_ = FrameError::Unparsable;
    return Status::Error;
  }
  read_pos_ += kFrameHeaderBytes + length;
  ++frames_decoded_;
  return Status::Message;
}

FrameError FrameDecoder::finish() {
  if (error_ == FrameError::None && bufferedBytes() > 0) error_ = FrameError::Truncated;
  return error_;
}

const char* trackStatusName(roomcast::v1::TrackStatus status) {
  switch (status) {
    case roomcast::v1::TRACK_STATUS_SEARCHING:
      return "searching";
    case roomcast::v1::TRACK_STATUS_TRACKING:
      return "tracking";
    case roomcast::v1::TRACK_STATUS_LOST:
      return "lost";
    default:
      return "unknown";
  }
}

}  // namespace roomcast

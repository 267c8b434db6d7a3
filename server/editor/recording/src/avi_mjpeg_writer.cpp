#include "roomcast/recording/avi_mjpeg_writer.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include <unistd.h>

namespace roomcast::recording {

namespace {

// AVI header offsets (bytes from the start of the file) of the fields patched at close().
constexpr long kRiffSizePos = 4;
constexpr long kAvihTotalFramesPos = 48;  // RIFF(12) + LIST hdrl(12) + 'avih'+size(8) + 16
constexpr long kAvihSuggestedBufferPos = 60;
constexpr long kStrhLengthPos = 140;  // 'strh' data starts at 108; dwLength at +32
constexpr long kStrhSuggestedBufferPos = 144;
constexpr std::uint32_t kAvifHasIndex = 0x10;
constexpr std::uint32_t kAviifKeyframe = 0x10;

void put32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put16(std::string& out, std::uint16_t v) {
  out += static_cast<char>(v & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
}
void fourcc(std::string& out, const char* cc) {
  out.append(cc, 4);
}

int fail() {
  return errno != 0 ? -errno : -EIO;
}

}  // namespace

JpegSize jpegSize(const std::string& jpeg) {
  const auto* p = reinterpret_cast<const unsigned char*>(jpeg.data());
  const std::size_t n = jpeg.size();
  if (n < 4 || p[0] != 0xFF || p[1] != 0xD8) return {};
  std::size_t i = 2;
  while (i + 4 <= n) {
    if (p[i] != 0xFF) return {};
    const unsigned char marker = p[i + 1];
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      i += 2;
      continue;
    }
    const std::size_t length = (static_cast<std::size_t>(p[i + 2]) << 8) | p[i + 3];
    if (length < 2) return {};
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC) carry the frame size.
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (i + 9 > n) return {};
      JpegSize size;
      size.height = (p[i + 5] << 8) | p[i + 6];
      size.width = (p[i + 7] << 8) | p[i + 8];
      return size;
    }
    if (marker == 0xDA || marker == 0xD9) return {};  // scan data before any SOF
    i += 2 + length;
  }
  return {};
}

AviMjpegWriter::~AviMjpegWriter() {
  close();
}

int AviMjpegWriter::open(const std::string& path, int width, int height, double fps) {
  close();
  if (width <= 0 || height <= 0 || !(fps > 0)) return -EINVAL;
  errno = 0;
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) return fail();
  path_ = path;
  index_.clear();
  movi_bytes_ = 0;
  max_chunk_ = 0;
  fps_ = fps;

  const auto w = static_cast<std::uint32_t>(width);
  const auto h = static_cast<std::uint32_t>(height);
  const auto rate = static_cast<std::uint32_t>(std::lround(fps * 1000.0));
  std::string hdr;
  fourcc(hdr, "RIFF");
  put32(hdr, 0);  // patched
  fourcc(hdr, "AVI ");
  fourcc(hdr, "LIST");
  put32(hdr, 4 + (8 + 56) + (12 + (8 + 56) + (8 + 40)));
  fourcc(hdr, "hdrl");
  fourcc(hdr, "avih");
  put32(hdr, 56);
  put32(hdr, static_cast<std::uint32_t>(std::lround(1e6 / fps)));  // dwMicroSecPerFrame
  put32(hdr, 0);                                                   // dwMaxBytesPerSec
  put32(hdr, 0);                                                   // dwPaddingGranularity
  put32(hdr, kAvifHasIndex);                                       // dwFlags
  put32(hdr, 0);                                                   // dwTotalFrames (patched)
  put32(hdr, 0);                                                   // dwInitialFrames
  put32(hdr, 1);                                                   // dwStreams
  put32(hdr, 0);  // dwSuggestedBufferSize (patched)
  put32(hdr, w);
  put32(hdr, h);
  for (int i = 0; i < 4; ++i) put32(hdr, 0);
  fourcc(hdr, "LIST");
  put32(hdr, 4 + (8 + 56) + (8 + 40));
  fourcc(hdr, "strl");
  fourcc(hdr, "strh");
  put32(hdr, 56);
  fourcc(hdr, "vids");
  fourcc(hdr, "MJPG");
  put32(hdr, 0);            // dwFlags
  put16(hdr, 0);            // wPriority
  put16(hdr, 0);            // wLanguage
  put32(hdr, 0);            // dwInitialFrames
  put32(hdr, 1000);         // dwScale
  put32(hdr, rate);         // dwRate: fps = rate / scale
  put32(hdr, 0);            // dwStart
  put32(hdr, 0);            // dwLength (patched)
  put32(hdr, 0);            // dwSuggestedBufferSize (patched)
  put32(hdr, 0xFFFFFFFFu);  // dwQuality: default
  put32(hdr, 0);            // dwSampleSize: 0 for video
  put16(hdr, 0);
  put16(hdr, 0);
  put16(hdr, static_cast<std::uint16_t>(w));
  put16(hdr, static_cast<std::uint16_t>(h));
  fourcc(hdr, "strf");
  put32(hdr, 40);
  put32(hdr, 40);  // BITMAPINFOHEADER.biSize
  put32(hdr, w);
  put32(hdr, h);
  put16(hdr, 1);          // biPlanes
  put16(hdr, 24);         // biBitCount
  fourcc(hdr, "MJPG");    // biCompression
  put32(hdr, w * h * 3);  // biSizeImage
  put32(hdr, 0);
  put32(hdr, 0);
  put32(hdr, 0);
  put32(hdr, 0);
  fourcc(hdr, "LIST");
  movi_list_size_pos_ = static_cast<long>(hdr.size());
  put32(hdr, 0);  // patched
  movi_fourcc_pos_ = static_cast<long>(hdr.size());
  fourcc(hdr, "movi");
  if (std::fwrite(hdr.data(), 1, hdr.size(), file_) != hdr.size()) {
    const int err = fail();
    std::fclose(file_);
    file_ = nullptr;
    return err;
  }
  return 0;
}

int AviMjpegWriter::writeFrame(const std::string& jpeg) {
  if (!file_) return -EBADF;
  if (jpeg.empty() || jpeg.size() > 0x7fffffffu) return -EINVAL;
  const auto size = static_cast<std::uint32_t>(jpeg.size());
  std::string chunk;
  fourcc(chunk, "00dc");
  put32(chunk, size);
  errno = 0;
  const std::uint32_t offset = static_cast<std::uint32_t>(4 + movi_bytes_);
  if (std::fwrite(chunk.data(), 1, chunk.size(), file_) != chunk.size() ||
      std::fwrite(jpeg.data(), 1, jpeg.size(), file_) != jpeg.size()) {
    return fail();
  }
  std::uint64_t written = 8 + jpeg.size();
  if (jpeg.size() % 2 != 0) {  // RIFF chunks are word aligned
    if (std::fputc(0, file_) == EOF) return fail();
    ++written;
  }
  index_.push_back({offset, size});
  movi_bytes_ += written;
  max_chunk_ = std::max(max_chunk_, size);
  return 0;
}

int AviMjpegWriter::writeAt(long offset, std::uint32_t value) {
  std::string bytes;
  put32(bytes, value);
  if (std::fseek(file_, offset, SEEK_SET) != 0) return fail();
  if (std::fwrite(bytes.data(), 1, 4, file_) != 4) return fail();
  return 0;
}

int AviMjpegWriter::close() {
  if (!file_) return 0;
  errno = 0;
  int result = 0;
  std::string idx;
  fourcc(idx, "idx1");
  put32(idx, static_cast<std::uint32_t>(index_.size() * 16));
  for (const auto& entry : index_) {
    fourcc(idx, "00dc");
    put32(idx, kAviifKeyframe);
    put32(idx, entry.offset);
    put32(idx, entry.size);
  }
  if (std::fwrite(idx.data(), 1, idx.size(), file_) != idx.size()) result = fail();
  const long end = std::ftell(file_);
  const auto frames = static_cast<std::uint32_t>(index_.size());
  if (result == 0) result = writeAt(kRiffSizePos, static_cast<std::uint32_t>(end - 8));
  if (result == 0) {
    result = writeAt(movi_list_size_pos_, static_cast<std::uint32_t>(4 + movi_bytes_));
  }
  if (result == 0) result = writeAt(kAvihTotalFramesPos, frames);
  if (result == 0) result = writeAt(kAvihSuggestedBufferPos, max_chunk_ + 8);
  if (result == 0) result = writeAt(kStrhLengthPos, frames);
  if (result == 0) result = writeAt(kStrhSuggestedBufferPos, max_chunk_ + 8);
  // A closed segment must survive a crash or power cut right after: flush and fsync.
  if (std::fflush(file_) != 0 && result == 0) result = fail();
  if (::fsync(fileno(file_)) != 0 && result == 0) result = fail();
  if (std::fclose(file_) != 0 && result == 0) result = fail();
  file_ = nullptr;
  return result;
}

}  // namespace roomcast::recording

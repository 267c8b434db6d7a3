#pragma once
// Length-prefixed framing of roomcast.v1.Envelope (see proto/roomcast.proto): a 4-byte
// big-endian body length, then the serialized Envelope. No sockets here: the decoder is fed
// byte chunks of any size and yields whole envelopes, so it is unit-tested without a network.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

namespace roomcast {

inline constexpr std::size_t kDefaultMaxFrameBytes = 8u * 1024u * 1024u;
inline constexpr std::size_t kFrameHeaderBytes = 4;

enum class FrameError {
  None,
  TooLarge,    // the announced length exceeds the maximum (checked before allocating)
  Truncated,   // the stream ended inside a frame (only reported by finish())
  Unparsable,  // the body is not a valid Envelope
};

std::string_view frameErrorName(FrameError error);

// Appends one framed envelope to `out`. Returns false when the envelope is larger than
// `max_bytes` (nothing is appended then).
bool appendFrame(const roomcast::v1::Envelope& envelope, std::string& out,
                 std::size_t max_bytes = kDefaultMaxFrameBytes);
std::string encodeFrame(const roomcast::v1::Envelope& envelope);

// Incremental decoder. Lifecycle: feed() bytes as they arrive, then call next() until it
// returns Status::NeedMore. After an error the decoder stays in that error (the connection
// is to be closed). Not thread-safe: one decoder per connection, used by its owner only.
class FrameDecoder {
 public:
  enum class Status { Message, NeedMore, Error };

  explicit FrameDecoder(std::size_t max_bytes = kDefaultMaxFrameBytes);

  // Buffers a chunk of the stream. Returns false (and enters TooLarge) as soon as a header
  // announcing an oversized body is seen; nothing is ever reserved from a header's length.
  bool feed(std::span<const std::uint8_t> bytes);
  bool feed(std::string_view bytes);

  // Extracts the next complete envelope into `out`.
  Status next(roomcast::v1::Envelope& out);

  // Called at end of stream: reports Truncated when a partial frame is pending.
  FrameError finish();

  FrameError error() const { return error_; }
  std::size_t bufferedBytes() const { return buffer_.size() - read_pos_; }
  std::size_t maxBytes() const { return max_bytes_; }
  // Changes the maximum for the frames not yet returned; the headers already buffered are
  // checked again (false and TooLarge when one is over a lowered maximum).
  bool setMaxBytes(std::size_t max_bytes);
  std::uint64_t framesDecoded() const { return frames_decoded_; }

 private:
  bool checkHeaders();

  std::size_t max_bytes_;
  std::vector<std::uint8_t> buffer_;
  std::size_t read_pos_ = 0;
  FrameError error_ = FrameError::None;
  std::uint64_t frames_decoded_ = 0;
};

// A track status as the worker's report line, /api/state and the logs say it: "searching",
// "tracking", "lost" or "unknown".
const char* trackStatusName(roomcast::v1::TrackStatus status);

}  // namespace roomcast

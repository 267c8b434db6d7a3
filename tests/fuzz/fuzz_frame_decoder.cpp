// libFuzzer target: the wire FrameDecoder fed hostile bytes in chunks of every size. The
// first byte picks the chunk size and the maximum frame size; the rest is the stream. The
// decoder must never allocate from an oversized header, never crash, and stay in its error
// once it reported one; every envelope it yields re-encodes within twice the maximum
// (protobuf widens a negative int32 read from a 5-byte varint to 10 bytes on re-encoding,
// so a message may legitimately grow, never by more than a factor of two).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "roomcast/common/framing.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t chunk = 1 + (data[0] & 0x3f);
  const std::size_t max_bytes = (data[0] & 0x80) ? 64 : 4096;
  roomcast::FrameDecoder decoder(max_bytes);
  std::span<const std::uint8_t> rest(data + 1, size - 1);
  roomcast::v1::Envelope env;
  bool failed = false;
  while (!rest.empty()) {
    const std::size_t n = std::min(chunk, rest.size());
    const bool ok = decoder.feed(rest.first(n));
    rest = rest.subspan(n);
    if (!ok) failed = true;
    for (;;) {
      const auto st = decoder.next(env);
      if (st == roomcast::FrameDecoder::Status::NeedMore) break;
      if (st == roomcast::FrameDecoder::Status::Error) {
        failed = true;
        break;
      }
      if (failed) std::abort();  // a message after an error: the decoder did not stay failed
      if (env.ByteSizeLong() > 2 * max_bytes + 16) std::abort();
    }
    if (failed && decoder.error() == roomcast::FrameError::None) std::abort();
    if (decoder.bufferedBytes() > max_bytes + roomcast::kFrameHeaderBytes + chunk) std::abort();
  }
  decoder.finish();
  return 0;
}

#pragma once
// readJpegHeader: the size of a JPEG image read from its markers, before anything decodes it.
// Bytes from the network (a worker's frames, thumbnails and head crops) may declare any size,
// and a decoder allocates what the frame header declares: the editor reads the header first
// and refuses an image larger than its camera or than editor.max_image_pixels, never decoding
// it. The reader checks SOI, walks the marker segments (fill bytes, standalone markers,
// length-prefixed segments) to the first frame header (SOFn: baseline, extended, progressive,
// lossless, arithmetic), reads precision, height, width and the number of components, and
// walks on to the first scan (SOS), refusing a second frame header on the way. Bytes between
// segments are skipped as libjpeg skips them, so the size read is the size the decoder will
// allocate for. It reads only
// the bytes it is given and allocates nothing: every declared length is checked against what
// is left. Pure computation, any thread.

#include <cstdint>
#include <string>
#include <string_view>

namespace roomcast {

// The bound on width x height that decodeJpeg() and editor.max_image_pixels default to (a 4K
// camera's 3840x2160 fits; a decoded 4096x4096 BGR image is 48 MiB).
constexpr std::uint64_t kDefaultMaxImagePixels = 4096ull * 4096ull;

struct JpegHeader {
  int width_px = 0;
  int height_px = 0;
  int components = 0;          // 1 (grey) .. 4 (CMYK)
  int precision_bits = 0;      // 8, 12 or 16
  std::uint8_t sof = 0;        // the frame marker's second byte (0xC0 baseline, 0xC2 progressive)
  std::size_t sos_offset = 0;  // where the first scan's marker starts
  std::uint64_t pixels() const {
    return static_cast<std::uint64_t>(width_px) * static_cast<std::uint64_t>(height_px);
  }
};

struct JpegHeaderResult {
  bool ok = false;
  JpegHeader header;
  std::string error;  // why not, with the offset: "truncated segment 0xC0 at byte 2"
};

// The header of the JPEG image in `bytes` (see the file's comment).
JpegHeaderResult readJpegHeader(std::string_view bytes);

// "" when `bytes` is a JPEG image whose header reads and whose size is within the limits,
// else why not ("JPEG header declares 60000x60000, larger than the camera's 640x480").
// A limit of 0 is not checked; `max_pixels` bounds width x height.
std::string checkJpegSize(std::string_view bytes, int max_width_px, int max_height_px,
                          std::uint64_t max_pixels, JpegHeader* header = nullptr);

}  // namespace roomcast

#include "roomcast/common/jpeg_header.hpp"

#include <fmt/format.h>

namespace roomcast {

namespace {

// SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC), which share the range.
bool isFrameMarker(std::uint8_t m) {
  return m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
}

// Markers without a length: TEM and RST0..RST7.
bool isStandalone(std::uint8_t m) {
  return m == 0x01 || (m >= 0xD0 && m <= 0xD7);
}

JpegHeaderResult fail(std::string why) {
  JpegHeaderResult r;
  r.error = std::move(why);
  return r;
}

}  // namespace

JpegHeaderResult readJpegHeader(std::string_view bytes) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(bytes.data());
  const std::size_t n = bytes.size();
  if (n < 4 || p[0] != 0xFF || p[1] != 0xD8) return fail("not a JPEG image (no SOI marker)");
  // A marker right after SOI, as OpenCV's JPEG signature wants (FF D8 FF): otherwise imdecode
  // hands the bytes to another decoder whose signature matches further in, such as DICOM's
  // "DICM" at byte 128, and GDCM asserts (aborts the process) on what follows.
  if (p[2] != 0xFF) return fail("not a JPEG image (no marker after SOI)");
  JpegHeaderResult r;
  bool have_frame = false;
  std::size_t pos = 2;
  for (;;) {
    // As libjpeg's next_marker(): bytes before the next 0xFF are skipped (libjpeg warns about
    // them and goes on), so are fill bytes and a stuffed 0xFF00; the decoder then reads the
    // same frame header as this reader.
    while (pos < n && p[pos] != 0xFF) ++pos;
    const std::size_t marker_at = pos;
    while (pos < n && p[pos] == 0xFF) ++pos;
    if (pos >= n) return fail(fmt::format("truncated header at byte {} (no scan)", marker_at));
    const std::uint8_t m = p[pos++];
    if (m == 0x00) continue;
    if (isStandalone(m)) continue;
    if (m == 0xD8) return fail(fmt::format("second SOI marker at byte {}", marker_at));
    if (m == 0xD9) return fail(fmt::format("end of image at byte {} before any scan", marker_at));
    if (pos + 2 > n)
      return fail(fmt::format("truncated segment 0x{:02X} at byte {}", m, marker_at));
    const std::size_t length = (std::size_t{p[pos]} << 8) | p[pos + 1];
    if (length < 2)
      return fail(fmt::format("segment 0x{:02X} at byte {} has length {}", m, marker_at, length));
    if (m == 0xDA) {  // SOS: the header ends here
      if (!have_frame) return fail(fmt::format("scan at byte {} before a frame header", marker_at));
      r.header.sos_offset = marker_at;
      r.ok = true;
      return r;
    }
    if (length > n - pos)
      return fail(fmt::format("truncated segment 0x{:02X} at byte {} (length {}, {} left)", m,
                              marker_at, length, n - pos));
    if (isFrameMarker(m)) {
      if (have_frame) return fail(fmt::format("second frame header at byte {}", marker_at));
      if (length < 8)
        return fail(fmt::format("frame header at byte {} has length {}", marker_at, length));
      const std::uint8_t* f = p + pos + 2;
      JpegHeader& h = r.header;
      h.sof = m;
      h.precision_bits = f[0];
      h.height_px = (int{f[1]} << 8) | f[2];
      h.width_px = (int{f[3]} << 8) | f[4];
      h.components = f[5];
      if (h.precision_bits != 8 && h.precision_bits != 12 && h.precision_bits != 16)
        return fail(
            fmt::format("frame header at byte {}: precision {} bits", marker_at, h.precision_bits));
      // Height 0 means "given later by a DNL marker": the size is not known before decoding.
      if (h.width_px == 0 || h.height_px == 0)
        return fail(
            fmt::format("frame header at byte {}: size {}x{}", marker_at, h.width_px, h.height_px));
      if (h.components < 1 || h.components > 4)
        return fail(fmt::format("frame header at byte {}: {} components", marker_at, h.components));
      if (length != 8 + 3 * static_cast<std::size_t>(h.components))
        return fail(fmt::format("frame header at byte {}: length {} for {} components", marker_at,
                                length, h.components));
      have_frame = true;
    }
    pos += length;
  }
}

std::string checkJpegSize(std::string_view bytes, int max_width_px, int max_height_px,
                          std::uint64_t max_pixels, JpegHeader* header) {
  const JpegHeaderResult r = readJpegHeader(bytes);
  if (!r.ok) return "unreadable JPEG header: " + r.error;
  const JpegHeader& h = r.header;
  if (header) *header = h;
  if ((max_width_px > 0 && h.width_px > max_width_px) ||
      (max_height_px > 0 && h.height_px > max_height_px))
    return fmt::format("JPEG header declares {}x{}, larger than {}x{}", h.width_px, h.height_px,
                       max_width_px, max_height_px);
  if (max_pixels > 0 && h.pixels() > max_pixels)
    return fmt::format("JPEG header declares {}x{} ({} pixels), more than the maximum {}",
                       h.width_px, h.height_px, h.pixels(), max_pixels);
  return {};
}

}  // namespace roomcast

// libFuzzer target: readJpegHeader / checkJpegSize on hostile bytes (what a worker may send as
// a frame, thumbnail or head crop). The reader must never read past the bytes given, never
// crash, and what it accepts must be a size it can stand behind: width and height > 0, 1..4
// components, the first scan inside the bytes, checkJpegSize agreeing with it. When the header
// reads and declares a small image (at most 64k pixels, so the decoder's work stays bounded),
// libjpeg (through OpenCV) decodes the same bytes: whatever it decodes must be of the size the
// reader read, since the editor's whole check rests on that.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <opencv2/imgcodecs.hpp>

#include "roomcast/common/jpeg_header.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const roomcast::JpegHeaderResult r = roomcast::readJpegHeader(bytes);
  const std::string check = roomcast::checkJpegSize(bytes, 0, 0, 0);
  if (r.ok != check.empty()) std::abort();
  if (!r.ok) {
    if (r.error.empty()) std::abort();
    return 0;
  }
  const roomcast::JpegHeader& h = r.header;
  if (h.width_px <= 0 || h.height_px <= 0 || h.width_px > 65535 || h.height_px > 65535)
    std::abort();
  if (h.components < 1 || h.components > 4) std::abort();
  if (h.sos_offset < 4 || h.sos_offset + 4 > size) std::abort();
  if (h.width_px > 1 && roomcast::checkJpegSize(bytes, h.width_px - 1, 0, 0).empty()) std::abort();
  if (!roomcast::checkJpegSize(bytes, h.width_px, h.height_px, h.pixels()).empty()) std::abort();
  if (h.pixels() > 65536) return 0;
  cv::Mat decoded;
  try {
    const cv::Mat buf(1, static_cast<int>(size), CV_8U, const_cast<std::uint8_t*>(data));
    decoded = cv::imdecode(buf, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception&) {
    return 0;
  }
  if (!decoded.empty() && (decoded.cols != h.width_px || decoded.rows != h.height_px)) std::abort();
  return 0;
}

#include "roomcast/http/mjpeg.hpp"

#include <fmt/format.h>

#include "roomcast/http/request_handler.hpp"

namespace roomcast::http {

std::string mjpegResponseHead() {
  // The no-cache set is the one µStreamer sends: some browsers and proxies otherwise
  // buffer or cache a multipart response.
  return fmt::format(
      "HTTP/1.1 200 OK\r\n"
      "Content-Type: multipart/x-mixed-replace;boundary={}\r\n"
      "Cache-Control: no-store, no-cache, must-revalidate, max-age=0\r\n"
      "Pragma: no-cache\r\n"
      "Expires: Mon, 3 Jan 2000 12:34:56 GMT\r\n"
      "X-Accel-Buffering: no\r\n"
      "{}"
      "Connection: close\r\n"
      "\r\n",
      kMjpegBoundary, securityHeaderLines());
}

std::string mjpegPartHead(const Frame& frame) {
  return fmt::format(
      "--{}\r\n"
      "Content-Type: image/jpeg\r\n"
      "Content-Length: {}\r\n"
      "X-Timestamp: {}.{:06d}\r\n"
      "X-Sequence: {}\r\n"
      "\r\n",
      kMjpegBoundary, frame.jpeg ? frame.jpeg->size() : 0, frame.capture_time_us / 1000000,
      static_cast<int>(frame.capture_time_us % 1000000), frame.sequence);
}

}  // namespace roomcast::http

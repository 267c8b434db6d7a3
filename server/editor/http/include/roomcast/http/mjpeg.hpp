#pragma once
// The MJPEG-over-HTTP wire format (multipart/x-mixed-replace), as µStreamer writes it and
// browsers, VLC, ffplay/ffmpeg (mpjpeg) and OBS read it: one response header, then per
// frame "--boundary", part headers with Content-Type and Content-Length, the JPEG, CRLF.

#include <string>

#include "roomcast/http/frame_hub.hpp"

namespace roomcast::http {

inline constexpr const char* kMjpegBoundary = "roomcastframe";

// The response head that starts a stream (HTTP/1.1 200, Connection: close).
std::string mjpegResponseHead();
// The headers of one part, ending with the blank line; the JPEG and "\r\n" follow.
std::string mjpegPartHead(const Frame& frame);
inline constexpr const char* kMjpegPartTail = "\r\n";

}  // namespace roomcast::http

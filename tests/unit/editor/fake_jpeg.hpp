#pragma once
// A JPEG header declaring width x height (one grey component, baseline), `tag` as its scan's
// bytes: enough for the editor's header check (readJpegHeader), not decodable (no tables).
// The editor's tests use it where a worker's frame is relayed, not decoded.
#include <string>

namespace fake {

inline std::string jpeg(int width, int height, const std::string& tag = {}) {
  std::string j("\xFF\xD8\xFF\xC0\x00\x0B\x08", 7);
  for (int v : {height >> 8, height & 0xFF, width >> 8, width & 0xFF}) j += static_cast<char>(v);
  j += std::string("\x01\x01\x11\x00", 4);
  j += std::string("\xFF\xDA\x00\x08\x01\x01\x00\x00\x3F\x00", 10);
  return j + tag + "\xFF\xD9";
}

}  // namespace fake

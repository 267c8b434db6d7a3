#include "roomcast/http/qr_svg.hpp"

#include <qrencode.h>

#include <memory>

namespace roomcast::http {

std::string qrSvg(const std::string& text, int module_px) {
  const std::unique_ptr<QRcode, decltype(&QRcode_free)> code(
      QRcode_encodeString(text.c_str(), 0, QR_ECLEVEL_M, QR_MODE_8, 1), &QRcode_free);
  if (!code) return {};
  const int n = code->width, quiet = 4, side = (n + 2 * quiet) * module_px;
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(side) +
                    "\" height=\"" + std::to_string(side) + "\" viewBox=\"0 0 " +
                    std::to_string(n + 2 * quiet) + " " + std::to_string(n + 2 * quiet) +
                    "\" shape-rendering=\"crispEdges\"><rect width=\"100%\" height=\"100%\" "
                    "fill=\"#fff\"/><path fill=\"#000\" d=\"";
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (code->data[y * n + x] & 1)  // bit 0: a dark module
        svg += "M" + std::to_string(x + quiet) + " " + std::to_string(y + quiet) + "h1v1h-1z";
  svg += "\"/></svg>\n";
  return svg;
}

}  // namespace roomcast::http

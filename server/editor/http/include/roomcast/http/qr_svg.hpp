#pragma once
// A QR code (libqrencode, error correction M) of `text` as an SVG image: one square per
// dark module, a quiet zone of four modules, `module_px` pixels per module. "" when the
// text cannot be encoded (too long for a QR code).
#include <string>

namespace roomcast::http {

std::string qrSvg(const std::string& text, int module_px = 6);

}  // namespace roomcast::http

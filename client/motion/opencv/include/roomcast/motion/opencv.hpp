#pragma once
// OpenCV adapters of the motion engine for the native programs (the header-only target
// roomcast_motion_opencv): a cv::Mat seen as a GreyImage, and the engine's geometry to and
// from OpenCV's. Only this header knows OpenCV; the engine's core (roomcast_motion) takes
// GreyImage alone, so it builds without OpenCV (the phone page's WebAssembly build).
//
// A view borrows: the cv::Mat must stay alive and unchanged while its GreyImage is used.
#include <stdexcept>

#include <opencv2/core.hpp>

#include "roomcast/motion/grey_image.hpp"

namespace roomcast::motion {

// A CV_8UC1 matrix as a GreyImage (an empty view for an empty matrix). Throws
// std::invalid_argument for any other type: convert colour frames with cv::cvtColor first.
inline GreyImage greyView(const cv::Mat& gray) {
  if (gray.empty()) return {};
  if (gray.type() != CV_8UC1)
    throw std::invalid_argument("motion engine: expected an 8-bit grey image (CV_8UC1)");
  return {gray.ptr<std::uint8_t>(0), gray.cols, gray.rows, static_cast<std::ptrdiff_t>(gray.step)};
}

inline Point fromCv(cv::Point p) {
  return {p.x, p.y};
}
inline Rect fromCv(const cv::Rect& r) {
  return {r.x, r.y, r.width, r.height};
}
inline cv::Point toCv(Point p) {
  return {p.x, p.y};
}
inline cv::Point2d toCv(Point2d p) {
  return {p.x, p.y};
}

}  // namespace roomcast::motion

#pragma once
// Reframer: digital pan/zoom around the tracked head, standing in for the seed's pan/tilt
// cameras that kept the target centred. The crop window keeps the frame's aspect, is
// 1/zoom of the frame, is centred on the head (a little below it, so the shoulders are in
// the picture), stays inside the image, and follows the head with an exponential time
// constant (reframe_smoothing_s); without a head it widens back to the whole frame. A cut
// to another camera jumps instead of gliding.
//
// Pure computation; not thread-safe (one owner).

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace roomcast::editor {

class Reframer {
 public:
  struct Params {
    double zoom = 2.0;         // >= 1
    double smoothing_s = 0.5;  // time constant of the glide
  };
  explicit Reframer(Params params) : params_(params) {}

  // The crop for a frame of `size` from `camera` at `time_us`, given the head ellipse's
  // bounding box (nullopt: no head).
  cv::Rect2d update(const std::string& camera, cv::Size size, const std::optional<cv::Rect2d>& head,
                    std::int64_t time_us);
  // The crop cut out and scaled back to `out_size`.
  static cv::Mat apply(const cv::Mat& frame, const cv::Rect2d& crop, cv::Size out_size);

 private:
  Params params_;
  std::string camera_;
  cv::Size size_;
  std::optional<cv::Rect2d> crop_;
  std::int64_t last_us_ = 0;
};

}  // namespace roomcast::editor

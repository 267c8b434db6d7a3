#include "roomcast/editor/reframer.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::editor {

cv::Rect2d Reframer::update(const std::string& camera, cv::Size size,
                            const std::optional<cv::Rect2d>& head, std::int64_t time_us) {
  const double W = size.width, H = size.height;
  cv::Rect2d target(0, 0, W, H);
  if (head && head->width > 0 && head->height > 0 && params_.zoom > 1.0) {
    const double w = W / params_.zoom, h = H / params_.zoom;
    // Head in the upper third of the picture: centre the window half a head below it.
    const double cx = head->x + head->width / 2;
    const double cy = head->y + head->height / 2 + 0.5 * head->height;
    target =
        cv::Rect2d(std::clamp(cx - w / 2, 0.0, W - w), std::clamp(cy - h / 2, 0.0, H - h), w, h);
  }
  const bool jump = !crop_ || camera != camera_ || size != size_ || time_us < last_us_;
  if (jump) {
    crop_ = target;
  } else {
    const double dt = static_cast<double>(time_us - last_us_) * 1e-6;
    const double a = params_.smoothing_s > 0 ? 1.0 - std::exp(-dt / params_.smoothing_s) : 1.0;
    crop_->x += a * (target.x - crop_->x);
    crop_->y += a * (target.y - crop_->y);
    crop_->width += a * (target.width - crop_->width);
    crop_->height += a * (target.height - crop_->height);
  }
  camera_ = camera;
  size_ = size;
  last_us_ = time_us;
  return *crop_;
}

cv::Mat Reframer::apply(const cv::Mat& frame, const cv::Rect2d& crop, cv::Size out_size) {
  cv::Rect r(static_cast<int>(std::lround(crop.x)), static_cast<int>(std::lround(crop.y)),
             static_cast<int>(std::lround(crop.width)), static_cast<int>(std::lround(crop.height)));
  r &= cv::Rect(0, 0, frame.cols, frame.rows);
  if (r.width < 2 || r.height < 2) return frame;
  cv::Mat out;
  cv::resize(frame(r), out, out_size, 0, 0, cv::INTER_LINEAR);
  return out;
}

}  // namespace roomcast::editor

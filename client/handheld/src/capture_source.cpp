#include "roomcast/handheld/capture_source.hpp"

#include <filesystem>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"

namespace roomcast::handheld {

CaptureSource::CaptureSource(std::string uri, CaptureParams params)
    : uri_(std::move(uri)), params_(std::move(params)) {}

bool CaptureSource::open(std::string& error) {
  close();
  if (params_.v4l2) {
    if (!std::filesystem::exists(params_.path)) {
      error = "no such device " + params_.path;
      return false;
    }
    if (!cap_.open(params_.path, cv::CAP_V4L2)) {
      error = "OpenCV V4L2 backend cannot open " + params_.path;
      return false;
    }
    if (params_.width_px > 0) cap_.set(cv::CAP_PROP_FRAME_WIDTH, params_.width_px);
    if (params_.height_px > 0) cap_.set(cv::CAP_PROP_FRAME_HEIGHT, params_.height_px);
    if (params_.fps > 0) cap_.set(cv::CAP_PROP_FPS, params_.fps);
  } else {
    if (!std::filesystem::exists(params_.path) && params_.path.find('%') == std::string::npos) {
      error = "no such file " + params_.path;
      return false;
    }
    if (!cap_.open(params_.path)) {
      error = "OpenCV cannot decode " + params_.path;
      return false;
    }
  }
  size_ = {static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH)),
           static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
  const double stream_fps = cap_.get(cv::CAP_PROP_FPS);
  fps_ = !params_.v4l2 && params_.fps > 0 ? params_.fps : (stream_fps > 0 ? stream_fps : 30.0);
  index_ = 0;
  start_ = std::chrono::steady_clock::now();
  return true;
}

bool CaptureSource::read(SourceFrame& frame) {
  if (!cap_.isOpened()) return false;
  if (!params_.v4l2 && params_.realtime) {
    std::this_thread::sleep_until(
        start_ + std::chrono::microseconds(static_cast<std::int64_t>(1e6 * index_ / fps_)));
  }
  if (!cap_.read(bgr_) || bgr_.empty()) {
    if (!params_.v4l2 && params_.loop && index_ > 0) {
      cap_.set(cv::CAP_PROP_POS_FRAMES, 0);
      if (!cap_.read(bgr_) || bgr_.empty()) return false;
    } else {
      last_error_ = params_.v4l2 ? "no data from " + params_.path : "end of " + params_.path;
      return false;
    }
  }
  if (bgr_.channels() == 3)
    cv::cvtColor(bgr_, frame.gray, cv::COLOR_BGR2GRAY);
  else if (bgr_.channels() == 4)
    cv::cvtColor(bgr_, frame.gray, cv::COLOR_BGRA2GRAY);
  else
    frame.gray = bgr_.clone();
  size_ = frame.gray.size();
  frame.index = index_++;
  frame.capture_us = wallTimeUs();
  frame.has_truth = false;
  return true;
}

void CaptureSource::close() {
  if (cap_.isOpened()) cap_.release();
}

}  // namespace roomcast::handheld

#include "roomcast/worker/file_source.hpp"

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"

namespace roomcast::worker {

std::optional<FileSource::Params> FileSource::parseParams(SourceUri& uri, std::string& error) {
  Params p;
  p.path = uri.path();
  p.loop = uri.getBool("loop", p.loop);
  p.realtime = uri.getBool("realtime", p.realtime);
  p.fps = uri.getDouble("fps", p.fps, 0, 1000);
  error = uri.finish();
  if (!error.empty()) return std::nullopt;
  return p;
}

FileSource::FileSource(Params params) : params_(std::move(params)) {
  info_.uri = "file:" + params_.path;
}

FileSource::~FileSource() {
  close();
}

int FileSource::open() {
  close();
  std::error_code ec;
  // A printf pattern (img/%04d.jpg) names an image sequence, which VideoCapture reads too.
  const bool sequence = params_.path.find('%') != std::string::npos;
  if (!sequence && !std::filesystem::is_regular_file(params_.path, ec)) {
    reason_ = "no such file: " + params_.path;
    state_ = SourceState::Offline;
    return -ENOENT;
  }
  if (!capture_.open(params_.path, cv::CAP_FFMPEG) && !capture_.open(params_.path, cv::CAP_ANY)) {
    reason_ = "cannot read video " + params_.path + " (not a format ffmpeg reads?)";
    state_ = SourceState::Offline;
    return -EINVAL;
  }
  const double file_fps = capture_.get(cv::CAP_PROP_FPS);
  info_.fps = params_.fps > 0
                  ? params_.fps
                  : (std::isfinite(file_fps) && file_fps > 0 && file_fps < 1000 ? file_fps : 30.0);
  info_.width_px = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
  info_.height_px = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  info_.live = params_.realtime;
  info_.jpeg_passthrough = false;
  info_.has_pan_tilt = false;
  start_mono_us_ = monotonicUs();
  paced_frames_ = 0;
  reason_.clear();
  state_ = SourceState::Online;
  return 0;
}

void FileSource::close() {
  if (capture_.isOpened()) capture_.release();
  if (state_ == SourceState::Online) state_ = SourceState::Closed;
}

std::shared_ptr<Frame> FileSource::grab(std::chrono::milliseconds timeout) {
  if (state_ != SourceState::Online) return nullptr;
  if (params_.realtime) {
    const std::int64_t due =
        start_mono_us_ + static_cast<std::int64_t>(std::llround(paced_frames_ * 1e6 / info_.fps));
    const std::int64_t wait = due - monotonicUs();
    if (wait > timeout.count() * 1000) {
      std::this_thread::sleep_for(timeout);
      return nullptr;
    }
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
    // Fell far behind (a stall): restart the schedule rather than bursting to catch up.
    if (-wait > 1000000) {
      start_mono_us_ = monotonicUs();
      paced_frames_ = 0;
    }
    ++paced_frames_;
  }
  cv::Mat image;
  if (!capture_.read(image) || image.empty()) {
    if (!params_.loop) {
      state_ = SourceState::Ended;
      reason_ = "end of file " + params_.path;
      return nullptr;
    }
    capture_.set(cv::CAP_PROP_POS_FRAMES, 0);
    if (!capture_.read(image) || image.empty()) {
      state_ = SourceState::Offline;
      reason_ = "no data: cannot read from the start of " + params_.path;
      return nullptr;
    }
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  info_.width_px = image.cols;
  info_.height_px = image.rows;
  auto frame = std::make_shared<Frame>(std::move(image));
  frame->capture_mono_us = monotonicUs();
  frame->capture_wall_us = wallTimeUs();
  return frame;
}

}  // namespace roomcast::worker

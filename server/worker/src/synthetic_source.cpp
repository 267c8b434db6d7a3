#include "roomcast/worker/synthetic_source.hpp"

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <thread>

#include "roomcast/common/clock.hpp"

namespace roomcast::worker {

std::optional<SyntheticSource::Params> SyntheticSource::parseParams(SourceUri& uri,
                                                                    std::string& error) {
  Params p;
  p.room_file = uri.path();
  p.camera_id = uri.getString("camera", "");
  p.seed = static_cast<std::uint64_t>(uri.getInt("seed", 1, 0, 2147483647));
  p.realtime = uri.getBool("realtime", p.realtime);
  p.frames = uri.getInt("frames", 0, 0, 2147483647);
  p.epoch_ms = uri.getDouble("epoch_ms", 0, 0, 1e15);
  error = uri.finish();
  if (error.empty() && p.camera_id.empty()) {
    error = "source '" + uri.text() + "': camera=ID is required";
  }
  if (!error.empty()) return std::nullopt;
  return p;
}

SyntheticSource::SyntheticSource(Params params) : params_(std::move(params)) {
  info_.uri = "synthetic:" + params_.room_file + "?camera=" + params_.camera_id;
}

SyntheticSource::~SyntheticSource() {
  close();
}

int SyntheticSource::open() {
  close();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(params_.room_file, ec)) {
    reason_ = "no such file: " + params_.room_file;
    state_ = SourceState::Offline;
    return -ENOENT;
  }
  try {
    const RoomConfig room = loadRoomConfig(params_.room_file);
    scene_ = std::make_unique<SyntheticScene>(room, params_.seed);
  } catch (const std::exception& e) {
    reason_ = e.what();
    state_ = SourceState::Offline;
    return -EINVAL;
  }
  camera_index_ = scene_->cameraIndex(params_.camera_id);
  if (camera_index_ < 0) {
    reason_ = "camera '" + params_.camera_id + "' is not in " + params_.room_file;
    scene_.reset();
    state_ = SourceState::Offline;
    return -EINVAL;
  }
  const auto& cam = scene_->cameras()[static_cast<std::size_t>(camera_index_)];
  info_.width_px = cam.image_size.width;
  info_.height_px = cam.image_size.height;
  info_.fps = scene_->fps();
  info_.live = params_.realtime;
  next_frame_ = 0;
  start_mono_us_ = monotonicUs();
  if (params_.epoch_ms > 0) startAt(std::llround(params_.epoch_ms * 1e3));
  reason_.clear();
  state_ = SourceState::Online;
  return 0;
}

void SyntheticSource::startAt(std::int64_t wall_us) {
  // A shared epoch on the wall clock, turned into this host's monotonic clock.
  start_mono_us_ = monotonicUs() + (wall_us - wallTimeUs());
}

void SyntheticSource::close() {
  scene_.reset();
  if (state_ == SourceState::Online) state_ = SourceState::Closed;
}

std::shared_ptr<Frame> SyntheticSource::grab(std::chrono::milliseconds timeout) {
  if (state_ != SourceState::Online) return nullptr;
  if (params_.frames > 0 && next_frame_ >= params_.frames) {
    state_ = SourceState::Ended;
    reason_ = "rendered " + std::to_string(params_.frames) + " frames";
    return nullptr;
  }
  if (params_.realtime) {
    const std::int64_t due =
        start_mono_us_ + static_cast<std::int64_t>(std::llround(next_frame_ * 1e6 / info_.fps));
    const std::int64_t wait = due - monotonicUs();
    if (wait > timeout.count() * 1000) {
      std::this_thread::sleep_for(timeout);
      return nullptr;
    }
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
  }
  cv::Mat image;
  scene_->render(next_frame_, camera_index_, image);
  ++next_frame_;
  auto frame = std::make_shared<Frame>(std::move(image));
  // Stamped when the image is delivered, as a camera driver stamps its buffer: the
  // rendering is the sensor, not part of the worker's latency.
  frame->capture_mono_us = monotonicUs();
  frame->capture_wall_us = wallTimeUs();
  return frame;
}

}  // namespace roomcast::worker

#include "roomcast/editor/programme.hpp"

#include <algorithm>
#include <vector>

#include <spdlog/spdlog.h>

#include "roomcast/common/image_codec.hpp"

namespace roomcast::editor {

namespace {
constexpr std::size_t kLatencyWindow = 4096;
}

Programme::Programme(const OutputSection& output, std::uint64_t max_image_pixels)
    : output_(output),
      reframer_(Reframer::Params{output.reframe_zoom, output.reframe_smoothing_s}),
      max_image_pixels_(max_image_pixels) {}

std::optional<ProgrammeFrame> Programme::offer(const std::string& camera_id, const JpegFrame& frame,
                                               const std::optional<cv::Rect2d>& head,
                                               std::int64_t now_us) {
  if (!frame.jpeg) return std::nullopt;
  // Pacing to programme_fps: the due time advances by whole periods (so a 30 fps camera
  // feeds a 30 fps programme without beating), and a cut is always shown at once.
  const auto period_us =
      output_.programme_fps > 0 ? static_cast<std::int64_t>(1e6 / output_.programme_fps) : 0;
  const bool cut = camera_id != last_camera_;
  // A frame up to a quarter period early counts as on time (camera clocks jitter).
  if (!cut && now_us + period_us / 4 < next_due_us_) {
    ++frames_skipped_;
    return std::nullopt;
  }
  next_due_us_ =
      (cut || now_us - next_due_us_ > period_us) ? now_us + period_us : next_due_us_ + period_us;
  last_camera_ = camera_id;

  ProgrammeFrame out;
  out.camera_id = camera_id;
  out.seq = frame.seq;
  out.capture_time_us = frame.capture_time_us;
  if (!output_.reframe) {
    out.jpeg = frame.jpeg;  // passthrough: the worker's (camera's) bytes, not re-encoded
    return out;
  }
  std::string why;
  cv::Mat image = decodeJpeg(*frame.jpeg, max_image_pixels_, &why);
  if (image.empty()) {
    // One line for the first, then one per hundred: a broken camera must not flood the log.
    if (++frames_undecodable_ % 100 == 1)
      spdlog::warn("Programme: frame {} of {} not reframed: {}; skipped ({} so far)", frame.seq,
                   camera_id, why, frames_undecodable_);
    return std::nullopt;
  }
  const cv::Rect2d crop = reframer_.update(camera_id, image.size(), head, frame.capture_time_us);
  const bool whole = crop.x <= 0.5 && crop.y <= 0.5 && crop.width >= image.cols - 1 &&
                     crop.height >= image.rows - 1;
  if (whole) {
    out.jpeg = frame.jpeg;
    return out;
  }
  std::string jpeg = encodeJpeg(Reframer::apply(image, crop, image.size()), output_.jpeg_quality);
  if (jpeg.empty()) return std::nullopt;
  out.jpeg = std::make_shared<const std::string>(std::move(jpeg));
  out.reframed = true;
  return out;
}

void Programme::noteSent(const ProgrammeFrame& frame, std::int64_t out_us) {
  ++frames_out_;
  last_out_us_ = out_us;
  latency_ms_.push_back(static_cast<double>(out_us - frame.capture_time_us) * 1e-3);
  while (latency_ms_.size() > kLatencyWindow) latency_ms_.pop_front();
}

double Programme::latencyMsPercentile(double p) const {
  if (latency_ms_.empty()) return -1;
  std::vector<double> v(latency_ms_.begin(), latency_ms_.end());
  const auto k = static_cast<std::size_t>(
      std::clamp(p / 100.0, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace roomcast::editor

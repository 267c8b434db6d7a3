#include "roomcast/editor/programme.hpp"

#include <algorithm>
#include <vector>

#include <spdlog/spdlog.h>

#include "roomcast/common/image_codec.hpp"

namespace roomcast::editor {

namespace {
constexpr std::size_t kLatencyWindow = 4096;
}

Programme::Programme(const OutputSection& output, std::uint64_t max_image_pixels, Deliver deliver)
    : output_(output),
      max_image_pixels_(max_image_pixels),
      deliver_(std::move(deliver)),
      reframer_(Reframer::Params{output.reframe_zoom, output.reframe_smoothing_s}) {
  if (output_.reframe) thread_ = std::thread([this] { runReframe(); });
}

Programme::~Programme() {
  stop();
}

void Programme::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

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
    std::lock_guard lock(mutex_);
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
  out.jpeg = frame.jpeg;  // passthrough: the worker's (camera's) bytes, not re-encoded
  if (!output_.reframe) return out;
  // The crop from the frame's size (the registry checked it against the JPEG header), so the
  // glide advances on this thread in frame order; the pixels are the reframe thread's.
  Job job;
  job.size = cv::Size(frame.width_px, frame.height_px);
  job.crop = reframer_.update(camera_id, job.size, head, frame.capture_time_us);
  job.whole = job.crop.x <= 0.5 && job.crop.y <= 0.5 && job.crop.width >= job.size.width - 1 &&
              job.crop.height >= job.size.height - 1;
  job.frame = std::move(out);
  job.offered_us = now_us;
  {
    std::lock_guard lock(mutex_);
    if (pending_) ++frames_skipped_;  // the thread is still busy: the freshest frame wins
    pending_ = std::move(job);
  }
  wake_.notify_one();
  return std::nullopt;
}

std::optional<ProgrammeFrame> Programme::reframe(const Job& job) {
  if (job.whole) return job.frame;  // the whole picture: the camera's bytes as they are
  std::string why;
  cv::Mat image = decodeJpeg(*job.frame.jpeg, max_image_pixels_, &why);
  if (!image.empty() && image.size() != job.size)
    why = "decoded " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
          ", the frame says " + std::to_string(job.size.width) + "x" +
          std::to_string(job.size.height);
  std::string jpeg;
  cv::Mat cut;
  if (why.empty()) {
    cut = Reframer::apply(image, job.crop, image.size());
    jpeg = encodeJpeg(cut, output_.jpeg_quality);
    if (jpeg.empty()) why = "the JPEG encoder failed";
  }
  if (!why.empty()) {
    std::uint64_t n = 0;
    {
      std::lock_guard lock(mutex_);
      n = ++frames_undecodable_;
    }
    // One line for the first, then one per hundred: a broken camera must not flood the log.
    if (n % 100 == 1)
      spdlog::warn("Programme: frame {} of {} not reframed: {}; skipped ({} so far)", job.frame.seq,
                   job.frame.camera_id, why, n);
    return std::nullopt;
  }
  ProgrammeFrame out = job.frame;
  out.jpeg = std::make_shared<const std::string>(std::move(jpeg));
  out.reframed = true;
  out.pixels = std::make_shared<const cv::Mat>(std::move(cut));
  return out;
}

void Programme::runReframe() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || pending_; });
      if (stopping_) return;
      job = std::move(*pending_);
      pending_.reset();
    }
    // decodeJpeg and encodeJpeg catch the codec's exceptions; nothing else here throws but
    // std::bad_alloc, which must not end the editor either.
    try {
      if (auto out = reframe(job)) {
        const std::int64_t out_us = deliver_ ? deliver_(*out, job.offered_us) : job.offered_us;
        if (deliver_) noteSent(*out, out_us);
      }
    } catch (const std::exception& e) {
      std::uint64_t n = 0;
      {
        std::lock_guard lock(mutex_);
        n = ++frames_undecodable_;
      }
      if (n % 100 == 1)
        spdlog::warn("Programme: frame {} of {} not reframed: {}; skipped ({} so far)",
                     job.frame.seq, job.frame.camera_id, e.what(), n);
    }
  }
}

void Programme::noteSent(const ProgrammeFrame& frame, std::int64_t out_us) {
  std::lock_guard lock(mutex_);
  ++frames_out_;
  last_out_us_ = out_us;
  latency_ms_.push_back(static_cast<double>(out_us - frame.capture_time_us) * 1e-3);
  while (latency_ms_.size() > kLatencyWindow) latency_ms_.pop_front();
}

double Programme::latencyMsPercentile(double p) const {
  std::vector<double> v;
  {
    std::lock_guard lock(mutex_);
    if (latency_ms_.empty()) return -1;
    v.assign(latency_ms_.begin(), latency_ms_.end());
  }
  const auto k = static_cast<std::size_t>(
      std::clamp(p / 100.0, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::uint64_t Programme::framesOut() const {
  std::lock_guard lock(mutex_);
  return frames_out_;
}

std::uint64_t Programme::framesSkipped() const {
  std::lock_guard lock(mutex_);
  return frames_skipped_;
}

std::uint64_t Programme::framesUndecodable() const {
  std::lock_guard lock(mutex_);
  return frames_undecodable_;
}

std::optional<std::int64_t> Programme::lastOutUs() const {
  std::lock_guard lock(mutex_);
  return last_out_us_;
}

}  // namespace roomcast::editor

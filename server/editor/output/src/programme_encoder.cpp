#include "roomcast/output/programme_encoder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/image_codec.hpp"

namespace roomcast::output {

namespace {
constexpr std::size_t kWindow = 1024;

void push(std::deque<double>& window, double v) {
  window.push_back(v);
  while (window.size() > kWindow) window.pop_front();
}

double percentile(const std::deque<double>& window, double p) {
  if (window.empty()) return -1;
  std::vector<double> v(window.begin(), window.end());
  const auto k = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}
}  // namespace

FramePacer::FramePacer(std::int64_t start_us, double fps)
    : start_us_(start_us), period_us_(1e6 / std::max(fps, 0.1)) {}

std::int64_t FramePacer::dueUs() const {
  return start_us_ +
         static_cast<std::int64_t>(std::llround(static_cast<double>(tick_) * period_us_));
}

std::uint64_t FramePacer::catchUp(std::int64_t now_us) {
  // The tick the clock is in now; the ones between the due tick and it are missed.
  const auto current =
      static_cast<std::int64_t>(std::floor(static_cast<double>(now_us - start_us_) / period_us_));
  if (current <= tick_) return 0;
  const auto missed = static_cast<std::uint64_t>(current - tick_);
  tick_ = current;
  return missed;
}

cv::Mat fitToSize(const cv::Mat& image, cv::Size size) {
  if (image.size() == size) return image;
  cv::Mat canvas(size, CV_8UC3, cv::Scalar::all(0));
  const double scale = std::min(static_cast<double>(size.width) / image.cols,
                                static_cast<double>(size.height) / image.rows);
  const int w = std::clamp(static_cast<int>(std::lround(image.cols * scale)), 1, size.width);
  const int h = std::clamp(static_cast<int>(std::lround(image.rows * scale)), 1, size.height);
  cv::resize(image, canvas(cv::Rect((size.width - w) / 2, (size.height - h) / 2, w, h)),
             cv::Size(w, h), 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return canvas;
}

ProgrammeEncoder::Options ProgrammeEncoder::optionsFrom(const RoomConfig& room) {
  Options o;
  o.h264 = room.output.h264;
  o.fps = room.output.programme_fps;
  o.max_image_pixels = room.editor.max_image_pixels;
  return o;
}

ProgrammeEncoder::ProgrammeEncoder(Options options) : options_(std::move(options)) {}

ProgrammeEncoder::~ProgrammeEncoder() {
  stop();
}

void ProgrammeEncoder::addSink(PacketSink* sink) {
  sinks_.push_back(sink);
}

void ProgrammeEncoder::start() {
  if (thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = false;
  }
  thread_ = std::thread([this] { run(); });
}

void ProgrammeEncoder::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ProgrammeEncoder::offer(std::shared_ptr<const std::string> jpeg,
                             std::shared_ptr<const cv::Mat> pixels, std::int64_t capture_time_us) {
  if (!jpeg && !pixels) return;
  bool first = false;
  {
    std::lock_guard lock(mutex_);
    ++stats_.frames_in;
    if (pending_) ++stats_.frames_replaced;  // not encoded yet: the freshest frame wins
    first = !stats_.open && last_.empty() && stats_.frames_in == 1;
    pending_ = Pending{std::move(jpeg), std::move(pixels), capture_time_us};
  }
  if (first) wake_.notify_all();  // the thread waits for the first frame to start its clock
}

void ProgrammeEncoder::noteTicksDropped(std::uint64_t n) {
  std::lock_guard lock(mutex_);
  stats_.ticks_dropped += n;
}

void ProgrammeEncoder::fail(const std::string& what) {
  std::uint64_t n = 0;
  {
    std::lock_guard lock(mutex_);
    n = ++stats_.errors;
    stats_.last_error = what;
  }
  if (n % 100 == 1) spdlog::warn("H.264 programme: {} ({} errors so far)", what, n);
}

bool ProgrammeEncoder::openEncoder(cv::Size source) {
  H264Encoder::Params p;
  p.width = options_.h264.width_px > 0 ? options_.h264.width_px : source.width & ~1;
  p.height = options_.h264.height_px > 0 ? options_.h264.height_px : source.height & ~1;
  p.fps = options_.fps;
  p.bitrate_kbps = options_.h264.bitrate_kbps;
  p.keyint_s = options_.h264.keyint_s;
  p.preset = options_.h264.preset;
  p.profile = options_.h264.profile;
  if (std::string err = encoder_.open(p); !err.empty()) {
    encoder_failed_ = true;
    spdlog::error("H.264 programme: {}; the programme is not encoded (MJPEG unaffected)", err);
    std::lock_guard lock(mutex_);
    ++stats_.errors;
    stats_.last_error = err;
    return false;
  }
  spdlog::info("H.264 programme: {}x{} at {} fps, {} kbit/s, key frame every {} s, {} {}", p.width,
               p.height, p.fps, p.bitrate_kbps, p.keyint_s, p.preset, p.profile);
  {
    std::lock_guard lock(mutex_);
    stats_.open = true;
    stats_.width = p.width;
    stats_.height = p.height;
  }
  for (auto* sink : sinks_) sink->onStream(encoder_.info());
  return true;
}

void ProgrammeEncoder::encodeTick(std::int64_t pts, std::int64_t wall_us) {
  if (encoder_failed_) return;
  std::optional<Pending> fresh;
  {
    std::lock_guard lock(mutex_);
    fresh.swap(pending_);
  }
  const std::int64_t t0 = monotonicUs();
  std::int64_t capture_us = 0;
  if (fresh) {
    cv::Mat image;
    if (fresh->pixels) {
      image = *fresh->pixels;
    } else {
      std::string why;
      image = decodeJpeg(*fresh->jpeg, options_.max_image_pixels, &why);
      if (image.empty())
        fail("a programme frame did not decode: " + why + "; the last one repeats");
    }
    if (!image.empty() && image.type() == CV_8UC3) {
      if (!encoder_.isOpen() && !openEncoder(image.size())) return;
      const cv::Size size(encoder_.params().width, encoder_.params().height);
      const bool scaled = image.size() != size;
      last_ = scaled ? fitToSize(image, size) : image;
      capture_us = fresh->capture_time_us;
      if (scaled) {
        std::lock_guard lock(mutex_);
        ++stats_.frames_scaled;
      }
    }
  }
  if (last_.empty()) return;  // nothing to show yet
  std::vector<EncodedPacket> packets;
  const bool force_key = key_requested_.exchange(false);
  if (std::string err = encoder_.encode(last_, pts, force_key, packets); !err.empty()) {
    fail("encoding failed: " + err);
    return;
  }
  const double encode_ms = static_cast<double>(monotonicUs() - t0) * 1e-3;
  std::uint64_t bytes = 0, keys = 0;
  for (auto& p : packets) {
    p.capture_time_us = capture_us;
    bytes += p.data.size();
    keys += p.key ? 1 : 0;
    auto shared = std::make_shared<const EncodedPacket>(std::move(p));
    for (auto* sink : sinks_) sink->onPacket(shared);
  }
  std::lock_guard lock(mutex_);
  ++stats_.frames_encoded;
  if (capture_us == 0) ++stats_.frames_repeated;
  stats_.bytes += bytes;
  stats_.key_frames += keys;
  push(encode_ms_, encode_ms);
  if (capture_us != 0)
    push(latency_ms_, static_cast<double>(wall_us - capture_us) * 1e-3 + encode_ms);
}

void ProgrammeEncoder::run() {
  // The clock starts with the first frame: before it there is nothing to show.
  {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [this] { return stopping_ || pending_.has_value(); });
    if (stopping_) return;
  }
  FramePacer pacer(monotonicUs(), options_.fps);
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      const auto due =
          std::chrono::steady_clock::time_point(std::chrono::microseconds(pacer.dueUs()));
      if (wake_.wait_until(lock, due, [this] { return stopping_; })) return;
    }
    if (const std::uint64_t missed = pacer.catchUp(monotonicUs())) noteTicksDropped(missed);
    encodeTick(pacer.tick(), options_.wall_clock ? options_.wall_clock() : wallTimeUs());
    pacer.next();
  }
}

ProgrammeEncoder::Stats ProgrammeEncoder::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  s.encode_ms_p50 = percentile(encode_ms_, 50);
  s.encode_ms_p99 = percentile(encode_ms_, 99);
  s.latency_ms_p50 = percentile(latency_ms_, 50);
  s.latency_ms_p99 = percentile(latency_ms_, 99);
  return s;
}

}  // namespace roomcast::output

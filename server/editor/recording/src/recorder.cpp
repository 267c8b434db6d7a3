#include "roomcast/recording/recorder.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"
#include "roomcast/recording/avi_mjpeg_writer.hpp"

namespace roomcast::recording {

namespace fs = std::filesystem;

struct Recorder::Segment {
  AviMjpegWriter writer;
  std::string final_path;
  std::int64_t start_us = 0;     // capture time of index 0
  std::int64_t last_index = -1;  // frame index last written
  JpegSize size;
  Frame last;  // repeated when a frame is late
};

Recorder::Options Recorder::optionsFrom(const RoomConfig& room) {
  Options options;
  options.dir = room.recording.dir;
  options.segment_s = room.recording.segment_s;
  options.fps = room.output.programme_fps;
  return options;
}

Recorder::Recorder(Options options, FrameHub& hub) : options_(std::move(options)), hub_(hub) {}

Recorder::~Recorder() {
  stop();
}

int Recorder::start() {
  if (thread_.joinable()) return 0;
  std::error_code ec;
  fs::create_directories(options_.dir, ec);
  if (ec) return -ec.value();
  for (const auto& entry : fs::directory_iterator(options_.dir, ec)) {
    if (entry.path().extension() == ".part") {
      spdlog::warn("Recording {} was left open by an earlier run (no index); keeping it",
                   entry.path().string());
    }
  }
  {
    std::lock_guard lock(mutex_);
    stopping_ = false;
  }
  thread_ = std::thread([this] { run(); });
  subscription_ = hub_.subscribe(options_.stream, [this](const Frame& frame) {
    std::lock_guard lock(mutex_);
    if (queue_.size() >= options_.queue_frames) {
      queue_.pop_front();  // the disk is behind: the freshest frames win
      ++stats_.frames_dropped;
    }
    queue_.push_back(frame);
    wake_.notify_one();
  });
  spdlog::info("Recording stream '{}' to {} in {} s segments", options_.stream, options_.dir,
               options_.segment_s);
  return 0;
}

void Recorder::stop() {
  if (!thread_.joinable()) return;
  subscription_.reset();
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void Recorder::run() {
  for (;;) {
    std::deque<Frame> batch;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      batch.swap(queue_);
      if (batch.empty() && stopping_) break;
    }
    for (const auto& frame : batch) write(frame);
  }
  closeSegment();
}

void Recorder::write(const Frame& frame) {
  const JpegSize size = jpegSize(*frame.jpeg);
  if (size.width == 0) {
    std::lock_guard lock(mutex_);
    ++stats_.frames_dropped;
    return;
  }
  const double period_us = 1e6 / options_.fps;
  if (segment_) {
    const bool too_long = static_cast<double>(frame.capture_time_us - segment_->start_us) >=
                          options_.segment_s * 1e6 - period_us / 2;
    const bool resized = size.width != segment_->size.width || size.height != segment_->size.height;
    if (too_long || resized || segment_->writer.full()) closeSegment();
  }
  if (!segment_) {
    if (monotonicUs() < retry_after_us_) {
      std::lock_guard lock(mutex_);
      ++stats_.frames_dropped;
      return;
    }
    if (openSegment(frame, size.width, size.height) != 0) return;
  }
  auto& seg = *segment_;
  auto index = static_cast<std::int64_t>(
      std::llround(static_cast<double>(frame.capture_time_us - seg.start_us) / period_us));
  if (index <= seg.last_index) {
    std::lock_guard lock(mutex_);
    ++stats_.frames_dropped;  // faster than the nominal rate (or clock went back)
    return;
  }
  std::int64_t repeats = index - seg.last_index - 1;
  const auto max_repeats = static_cast<std::int64_t>(options_.max_gap_s * options_.fps);
  if (repeats > max_repeats) {
    // A long pause (nothing published): cut it out rather than fill it.
    seg.start_us += static_cast<std::int64_t>(static_cast<double>(repeats) * period_us);
    repeats = 0;
  }
  std::uint64_t written = 0, bytes = 0, repeated = 0;
  int result = 0;
  for (std::int64_t i = 0; i < repeats && seg.last.jpeg && result == 0; ++i) {
    result = seg.writer.writeFrame(*seg.last.jpeg);
    ++written;
    ++repeated;
    bytes += seg.last.jpeg->size();
  }
  if (result == 0) result = seg.writer.writeFrame(*frame.jpeg);
  if (result == 0) {
    ++written;
    bytes += frame.jpeg->size();
    seg.last_index = seg.last_index + repeats + 1;
    seg.last = frame;
  }
  {
    std::lock_guard lock(mutex_);
    stats_.frames_written += written;
    stats_.frames_repeated += repeated;
    stats_.bytes_written += bytes;
  }
  if (result != 0) {
    spdlog::error("Writing {} failed: {}; closing it and starting a new segment in 1 s",
                  seg.final_path, std::strerror(-result));
    {
      std::lock_guard lock(mutex_);
      ++stats_.errors;
    }
    closeSegment();
    retry_after_us_ = monotonicUs() + 1000000;
  }
}

int Recorder::openSegment(const Frame& frame, int width, int height) {
  const std::time_t seconds = static_cast<std::time_t>(frame.capture_time_us / 1000000);
  std::tm tm{};
  localtime_r(&seconds, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", &tm);
  auto seg = std::make_unique<Segment>();
  seg->final_path = (fs::path(options_.dir) /
                     fmt::format("{}-{}-{:04d}.avi", options_.prefix, stamp, segment_counter_++))
                        .string();
  seg->start_us = frame.capture_time_us;
  seg->size = {width, height};
  const int result = seg->writer.open(seg->final_path + ".part", width, height, options_.fps);
  if (result != 0) {
    {
      std::lock_guard lock(mutex_);
      ++stats_.errors;
      stats_.recording = false;
    }
    // Errors are states: logged once when opening starts failing, not on every retry.
    if (!open_failing_) {
      spdlog::error("Cannot open recording {}: {}; retrying every second", seg->final_path,
                    std::strerror(-result));
    }
    open_failing_ = true;
    retry_after_us_ = monotonicUs() + 1000000;
    return result;
  }
  if (open_failing_) spdlog::info("Recording to {} works again", options_.dir);
  open_failing_ = false;
  {
    std::lock_guard lock(mutex_);
    stats_.recording = true;
    stats_.current_segment = seg->final_path;
  }
  spdlog::info("Recording segment {} ({}x{} at {} fps) started", seg->final_path, width, height,
               options_.fps);
  segment_ = std::move(seg);
  return 0;
}

void Recorder::closeSegment() {
  if (!segment_) return;
  auto seg = std::move(segment_);
  const std::uint32_t frames = seg->writer.frames();
  const int result = seg->writer.close();
  std::error_code ec;
  if (result == 0 && frames > 0) {
    fs::rename(seg->final_path + ".part", seg->final_path, ec);
  } else {
    fs::remove(seg->final_path + ".part", ec);  // empty or broken: nothing worth keeping
  }
  std::lock_guard lock(mutex_);
  stats_.recording = false;
  stats_.current_segment.clear();
  if (result != 0 || ec) {
    ++stats_.errors;
    spdlog::error("Closing recording {} failed: {}", seg->final_path,
                  result != 0 ? std::strerror(-result) : ec.message());
    return;
  }
  if (frames == 0) return;
  ++stats_.segments_closed;
  stats_.last_closed_segment = seg->final_path;
  spdlog::info("Recording segment {} closed: {} frames, {:.1f} s; the next one starts now",
               seg->final_path, frames, frames / options_.fps);
}

Recorder::Stats Recorder::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void Recorder::appendMetrics(PrometheusText& text) const {
  const Stats s = stats();
  text.gauge("roomcast_recording_active", "1 while a recording segment is open",
             s.recording ? 1 : 0);
  text.counter("roomcast_recording_segments_total", "recording segments closed",
               static_cast<double>(s.segments_closed));
  text.counter("roomcast_recording_frames_total", "frames written to recordings",
               static_cast<double>(s.frames_written));
  text.counter("roomcast_recording_repeated_frames_total",
               "frames repeated in recordings to keep the time base",
               static_cast<double>(s.frames_repeated));
  text.counter("roomcast_recording_dropped_frames_total",
               "programme frames not recorded (disk behind, over the nominal rate)",
               static_cast<double>(s.frames_dropped));
  text.counter("roomcast_recording_bytes_total", "JPEG bytes written to recordings",
               static_cast<double>(s.bytes_written));
  text.counter("roomcast_recording_errors_total", "recording open/write/close errors",
               static_cast<double>(s.errors));
}

}  // namespace roomcast::recording

#include "roomcast/output/publisher.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"

namespace roomcast::output {

namespace {
double percentileOf(const std::deque<double>& window, double p) {
  if (window.empty()) return -1;
  std::vector<double> v(window.begin(), window.end());
  const auto k = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}
}  // namespace

const char* Publisher::stateName(State s) {
  switch (s) {
    case State::Idle:
      return "idle";
    case State::Connecting:
      return "connecting";
    case State::Publishing:
      return "publishing";
    case State::Waiting:
      return "waiting";
    case State::Stopped:
      return "stopped";
  }
  return "?";
}

Publisher::Publisher(Options options)
    : options_(std::move(options)),
      shown_url_(redactUrl(options_.url)),
      backoff_(options_.backoff) {
  stats_.url = shown_url_;
}

Publisher::~Publisher() {
  stop();
}

void Publisher::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { run(); });
}

void Publisher::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  stats_.state = State::Stopped;
}

bool Publisher::cancelled() const {
  std::lock_guard lock(mutex_);
  return stopping_;
}

void Publisher::onStream(const StreamInfo& info) {
  {
    std::lock_guard lock(mutex_);
    stream_ = info;
    ++stream_generation_;
  }
  wake_.notify_all();
}

void Publisher::onPacket(const std::shared_ptr<const EncodedPacket>& packet) {
  bool ask_key = false;
  {
    std::lock_guard lock(mutex_);
    if (!accepting_) return;  // not connected: nothing waits for the server
    if (queue_.size() >= options_.queue_packets) {
      // The network is behind: drop what waits and start again at a key frame.
      stats_.dropped += queue_.size();
      queue_.clear();
      need_key_ = true;
      ask_key = true;
    }
    if (need_key_ && !packet->key) {
      ++stats_.dropped;
      ask_key = true;
    } else {
      need_key_ = false;
      queue_.push_back(packet);
    }
  }
  if (ask_key && options_.request_key_frame) options_.request_key_frame();
  wake_.notify_all();
}

void Publisher::setState(State s, const std::string& error) {
  std::lock_guard lock(mutex_);
  stats_.state = s;
  if (!error.empty()) stats_.last_error = error;
}

void Publisher::run() {
  for (;;) {
    StreamInfo info;
    std::uint64_t generation = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || stream_.has_value(); });
      if (stopping_) return;
      info = *stream_;
      generation = stream_generation_;
    }
    if (publishOnce(info, generation)) continue;  // the stream changed: reconnect at once
    // Lost or refused: wait, then try again.
    const double delay = backoff_.nextDelayS();
    {
      std::unique_lock lock(mutex_);
      stats_.state = State::Waiting;
      retry_at_us_ = monotonicUs() + static_cast<std::int64_t>(delay * 1e6);
      if (wake_.wait_for(lock, std::chrono::duration<double>(delay), [this] { return stopping_; }))
        return;
    }
  }
}

// Returns true when it ended because the stream changed (a new size), false on a failure.
bool Publisher::publishOnce(const StreamInfo& info, std::uint64_t generation) {
  setState(State::Connecting);
  Muxer muxer;
  Muxer::Options mo;
  mo.format = formatForUrl(options_.url);
  mo.io_timeout_s = options_.io_timeout_s;
  mo.cancel = [this] { return cancelled(); };
  if (mo.format == "rtsp") mo.options.emplace_back("rtsp_transport", "tcp");
  std::uint64_t failures = 0;
  if (std::string err = muxer.open(options_.url, info, mo); !err.empty()) {
    if (cancelled()) return false;  // stopped while connecting: not a failure
    {
      std::lock_guard lock(mutex_);
      failures = ++stats_.failures;
      stats_.last_error = err;
    }
    if (backoff_.attempts() == 0)
      spdlog::warn(
          "Publishing the programme to {} failed: {}; retrying with back-off up to {:.0f} s",
          shown_url_, err, options_.backoff.max_s);
    else
      spdlog::debug("Publishing to {} failed again: {} ({} failures)", shown_url_, err, failures);
    return false;
  }
  const int attempts = backoff_.attempts();
  backoff_.reset();
  {
    std::lock_guard lock(mutex_);
    ++stats_.connects;
    stats_.state = State::Publishing;
    stats_.last_error.clear();
    publishing_since_us_ = monotonicUs();
    queue_.clear();
    need_key_ = true;
    accepting_ = true;
  }
  spdlog::info("Publishing the programme to {} ({}x{} H.264{})", shown_url_, info.width,
               info.height,
               attempts > 0 ? fmt::format(", after {} failed attempts", attempts) : "");
  if (options_.request_key_frame) options_.request_key_frame();
  std::string error;
  bool changed = false;
  std::uint64_t sent = 0, sent_bytes = 0;
  const std::int64_t since = monotonicUs();
  for (;;) {
    std::shared_ptr<const EncodedPacket> packet;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, std::chrono::seconds(1), [&] {
        return stopping_ || !queue_.empty() || stream_generation_ != generation;
      });
      if (stopping_) break;
      if (stream_generation_ != generation) {
        changed = true;
        break;
      }
      if (queue_.empty()) continue;
      packet = std::move(queue_.front());
      queue_.pop_front();
    }
    const std::uint64_t before = muxer.bytesWritten();
    if (std::string err = muxer.write(*packet); !err.empty()) {
      error = err;
      break;
    }
    const std::uint64_t after = muxer.bytesWritten();
    const std::uint64_t bytes = after > before ? after - before : packet->data.size();
    ++sent;
    sent_bytes += bytes;
    std::lock_guard lock(mutex_);
    ++stats_.packets;
    stats_.bytes += bytes;
    if (packet->capture_time_us != 0) {
      latency_ms_.push_back(static_cast<double>(wallTimeUs() - packet->capture_time_us) * 1e-3);
      while (latency_ms_.size() > 1024) latency_ms_.pop_front();
    }
  }
  {
    std::lock_guard lock(mutex_);
    accepting_ = false;
    queue_.clear();
  }
  const bool stopping = cancelled();
  muxer.close(error.empty());  // a dead connection gets no trailer
  const std::string sent_text = fmt::format("{} packets, {} bytes in {:.1f} s", sent, sent_bytes,
                                            (monotonicUs() - since) * 1e-6);
  if (stopping) {
    spdlog::info("Publishing the programme to {} ended (the editor stops): {} sent", shown_url_,
                 sent_text);
    return false;
  }
  if (changed) {
    spdlog::info("Publishing to {}: the programme's size changed after {}; reconnecting",
                 shown_url_, sent_text);
    return true;
  }
  {
    std::lock_guard lock(mutex_);
    failures = ++stats_.failures;
    stats_.last_error = error;
  }
  spdlog::warn(
      "Publishing the programme to {} stopped: {} after {} ({} failures); reconnecting with "
      "back-off",
      shown_url_, error, sent_text, failures);
  return false;
}

Publisher::Stats Publisher::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  const std::int64_t now = monotonicUs();
  if (s.state == State::Waiting) s.retry_in_s = std::max<double>(0, (retry_at_us_ - now) * 1e-6);
  if (s.state == State::Publishing) s.publishing_s = (now - publishing_since_us_) * 1e-6;
  s.latency_ms_p50 = percentileOf(latency_ms_, 50);
  s.latency_ms_p99 = percentileOf(latency_ms_, 99);
  return s;
}

}  // namespace roomcast::output

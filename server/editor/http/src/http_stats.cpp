#include "roomcast/http/http_stats.hpp"

namespace roomcast::http {

ViewerSlot::ViewerSlot(std::shared_ptr<HttpStats> stats, std::string stream)
    : stats_(std::move(stats)), stream_(std::move(stream)) {}

ViewerSlot::~ViewerSlot() {
  stats_->releaseViewer(stream_);
}

std::unique_ptr<ViewerSlot> HttpStats::tryAcquireViewer(const std::string& stream) {
  int current = viewers_.load();
  do {
    if (current >= max_viewers_) return nullptr;
  } while (!viewers_.compare_exchange_weak(current, current + 1));
  {
    std::lock_guard lock(mutex_);
    ++viewers_by_stream_[stream];
  }
  return std::make_unique<ViewerSlot>(shared_from_this(), stream);
}

void HttpStats::releaseViewer(const std::string& stream) {
  viewers_.fetch_sub(1);
  std::lock_guard lock(mutex_);
  --viewers_by_stream_[stream];
}

std::map<std::string, int> HttpStats::viewersByStream() const {
  std::lock_guard lock(mutex_);
  return viewers_by_stream_;
}

void HttpStats::countRequest(int status) {
  std::lock_guard lock(mutex_);
  ++requests_by_status_[status];
}

void HttpStats::countFrameSent(const std::string& stream, double latency_s) {
  latency_.observe(latency_s);
  std::lock_guard lock(mutex_);
  ++streams_[stream].sent;
}

void HttpStats::countFrameSkipped(const std::string& stream) {
  std::lock_guard lock(mutex_);
  ++streams_[stream].skipped;
}

std::map<std::string, HttpStats::StreamCounters> HttpStats::streamCounters() const {
  std::lock_guard lock(mutex_);
  return streams_;
}

void HttpStats::appendMetrics(PrometheusText& text) const {
  std::map<int, std::uint64_t> requests;
  std::map<std::string, int> viewers;
  std::map<std::string, StreamCounters> streams;
  {
    std::lock_guard lock(mutex_);
    requests = requests_by_status_;
    viewers = viewers_by_stream_;
    streams = streams_;
  }
  text.gauge("roomcast_viewers", "MJPEG viewers connected, all streams", viewers_.load());
  for (const auto& [stream, count] : viewers) {
    text.gauge("roomcast_stream_viewers", "MJPEG viewers connected to a stream", count,
               {{"stream", stream}});
  }
  text.gauge("roomcast_http_max_viewers", "output.max_viewers", max_viewers_);
  for (const auto& [stream, c] : streams) {
    text.counter("roomcast_http_frames_sent_total", "MJPEG parts written to viewers",
                 static_cast<double>(c.sent), {{"stream", stream}});
  }
  for (const auto& [stream, c] : streams) {
    text.counter("roomcast_http_frames_skipped_total",
                 "frames a slow viewer skipped (a fresher one replaced it)",
                 static_cast<double>(c.skipped), {{"stream", stream}});
  }
  text.histogram("roomcast_http_frame_latency_seconds",
                 "publish to last byte of the part handed to the socket", latency_.snapshot());
  text.counter("roomcast_http_bytes_sent_total", "bytes written to HTTP clients",
               static_cast<double>(bytes_sent_.load()));
  text.counter("roomcast_http_operator_refused_total",
               "POST /api/operator refused before the editor (no token, no X-Requested-With, "
               "not POST)",
               static_cast<double>(operator_refused_.load()));
  for (const auto& [status, count] : requests) {
    text.counter("roomcast_http_requests_total", "HTTP requests answered, by status",
                 static_cast<double>(count), {{"code", std::to_string(status)}});
  }
  text.gauge("roomcast_http_connections", "open HTTP connections", connections_.load());
  text.counter("roomcast_http_connections_rejected_total",
               "connections closed at once because too many were open",
               static_cast<double>(rejected_connections_.load()));
  text.counter("roomcast_http_refused_total", "requests refused by the access checks",
               static_cast<double>(host_refused_.load()), {{"reason", "host"}});
  text.counter("roomcast_http_refused_total", "requests refused by the access checks",
               static_cast<double>(origin_refused_.load()), {{"reason", "origin"}});
  text.counter("roomcast_http_refused_total", "requests refused by the access checks",
               static_cast<double>(unauthorized_.load()), {{"reason", "token"}});
  text.gauge("roomcast_http_websockets", "open WebSocket sessions of the phone page",
             websockets_.load());
  for (const auto& reason : {"cap", "too_big", "text"}) {
    std::uint64_t count = 0;
    {
      std::lock_guard lock(mutex_);
      if (const auto it = websocket_refused_.find(reason); it != websocket_refused_.end())
        count = it->second;
    }
    text.counter("roomcast_http_websocket_refused_total",
                 "WebSocket upgrades or sessions refused by the HTTP layer",
                 static_cast<double>(count), {{"reason", reason}});
  }
  text.gauge("roomcast_http_unauthenticated_connections",
             "open connections that have not yet passed the access checks",
             unauthenticated_.load());
  text.counter("roomcast_http_unauthenticated_closed_total",
               "unauthenticated connections closed by the caps or the header timeout",
               static_cast<double>(unauthenticated_evicted_.load()), {{"reason", "cap"}});
  text.counter("roomcast_http_unauthenticated_closed_total",
               "unauthenticated connections closed by the caps or the header timeout",
               static_cast<double>(header_timeouts_.load()), {{"reason", "header_timeout"}});
}

void HttpStats::countWebSocketRefused(const std::string& reason) {
  std::lock_guard lock(mutex_);
  ++websocket_refused_[reason];
}

std::map<std::string, std::uint64_t> HttpStats::webSocketRefused() const {
  std::lock_guard lock(mutex_);
  return websocket_refused_;
}

}  // namespace roomcast::http

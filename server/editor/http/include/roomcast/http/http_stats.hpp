#pragma once
// HttpStats: the HTTP output's own counters (requests by status, open connections, viewers
// per stream, bytes and frames served, frames skipped for slow viewers, publish-to-served
// latency) and the viewer places limited by output.max_viewers. Shared (shared_ptr) by the
// server, its sessions and the request handler; every method is thread-safe.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "roomcast/http/prometheus_text.hpp"

namespace roomcast::http {

class HttpStats;

// One place among the max_viewers MJPEG viewers; released by the destructor.
class ViewerSlot {
 public:
  ViewerSlot(std::shared_ptr<HttpStats> stats, std::string stream);
  ~ViewerSlot();
  ViewerSlot(const ViewerSlot&) = delete;
  ViewerSlot& operator=(const ViewerSlot&) = delete;
  const std::string& stream() const { return stream_; }

 private:
  std::shared_ptr<HttpStats> stats_;
  std::string stream_;
};

class HttpStats : public std::enable_shared_from_this<HttpStats> {
 public:
  explicit HttpStats(int max_viewers) : max_viewers_(max_viewers) {}

  // A viewer place for `stream`, or null when max_viewers viewers are already watching.
  std::unique_ptr<ViewerSlot> tryAcquireViewer(const std::string& stream);
  int viewers() const { return viewers_.load(); }
  std::map<std::string, int> viewersByStream() const;
  int maxViewers() const { return max_viewers_; }

  void countRequest(int status);
  void countConnection(int delta) { connections_.fetch_add(delta); }
  void countRejectedConnection() { rejected_connections_.fetch_add(1); }
  // A POST /api/operator refused before it reached the editor (no token, no
  // X-Requested-With, wrong method); the editor counts those it refuses itself.
  void countOperatorRefused() { operator_refused_.fetch_add(1); }
  std::uint64_t operatorRefused() const { return operator_refused_.load(); }
  int connections() const { return connections_.load(); }
  // Access refused by the request handler: a Host not of this editor (421), an Origin not
  // of this dashboard on a state-changing request (403), no or a wrong token (401).
  void countHostRefused() { host_refused_.fetch_add(1); }
  void countOriginRefused() { origin_refused_.fetch_add(1); }
  void countUnauthorized() { unauthorized_.fetch_add(1); }
  std::uint64_t hostRefused() const { return host_refused_.load(); }
  std::uint64_t originRefused() const { return origin_refused_.load(); }
  std::uint64_t unauthorized() const { return unauthorized_.load(); }
  // Connections that have not yet sent a request that passed the access checks: how many
  // are open, how many the caps closed to make room, how many sent no whole request before
  // the header timeout (counted from accept).
  void countUnauthenticated(int delta) { unauthenticated_.fetch_add(delta); }
  void countUnauthenticatedEvicted() { unauthenticated_evicted_.fetch_add(1); }
  void countHeaderTimeout() { header_timeouts_.fetch_add(1); }
  int unauthenticatedConnections() const { return unauthenticated_.load(); }
  std::uint64_t unauthenticatedEvicted() const { return unauthenticated_evicted_.load(); }
  std::uint64_t headerTimeouts() const { return header_timeouts_.load(); }
  // The phone page's WebSocket sessions (/handheld/ws): open ones, and those refused or
  // closed for a reason of the HTTP layer: "cap" (too many open), "too_big" (a message over
  // the limit), "text" (a text message; the protocol is binary Envelopes).
  void countWebSocket(int delta) { websockets_.fetch_add(delta); }
  void countWebSocketRefused(const std::string& reason);
  int webSockets() const { return websockets_.load(); }
  std::map<std::string, std::uint64_t> webSocketRefused() const;
  void countBytes(std::uint64_t bytes) { bytes_sent_.fetch_add(bytes); }
  // A frame written to a viewer of `stream`, `latency_s` after it was published.
  void countFrameSent(const std::string& stream, double latency_s);
  void countFrameSkipped(const std::string& stream);

  struct StreamCounters {
    std::uint64_t sent = 0, skipped = 0;
  };
  std::map<std::string, StreamCounters> streamCounters() const;
  std::uint64_t bytesSent() const { return bytes_sent_.load(); }
  Histogram::Snapshot latency() const { return latency_.snapshot(); }

  // Appends every roomcast_http_* / roomcast_viewers metric.
  void appendMetrics(PrometheusText& text) const;

 private:
  friend class ViewerSlot;
  void releaseViewer(const std::string& stream);

  const int max_viewers_;
  std::atomic<int> viewers_{0};
  std::atomic<int> connections_{0};
  std::atomic<std::uint64_t> rejected_connections_{0};
  std::atomic<std::uint64_t> operator_refused_{0};
  std::atomic<std::uint64_t> host_refused_{0};
  std::atomic<std::uint64_t> origin_refused_{0};
  std::atomic<std::uint64_t> unauthorized_{0};
  std::atomic<int> unauthenticated_{0};
  std::atomic<std::uint64_t> unauthenticated_evicted_{0};
  std::atomic<std::uint64_t> header_timeouts_{0};
  std::atomic<std::uint64_t> bytes_sent_{0};
  std::atomic<int> websockets_{0};
  Histogram latency_{Histogram::latencyBoundsS()};
  mutable std::mutex mutex_;
  std::map<std::string, int> viewers_by_stream_;
  std::map<int, std::uint64_t> requests_by_status_;
  std::map<std::string, StreamCounters> streams_;
  std::map<std::string, std::uint64_t> websocket_refused_;
};

}  // namespace roomcast::http

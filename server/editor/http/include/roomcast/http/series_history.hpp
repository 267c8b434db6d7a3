#pragma once
// SeriesHistory: per key (camera id), the recent samples of one value (rho against the
// front model) over a sliding window, decimated to at most `rate_hz`, for the dashboard's
// live plot (the /api/state field cameras[].rho_history). With it a freshly opened
// dashboard shows the whole last minute, not only what it has polled itself.
// Lifecycle: plain value type; not thread-safe (the editor keeps it under its state lock).

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace roomcast::http {

class SeriesHistory {
 public:
  explicit SeriesHistory(double window_s = 60.0, double rate_hz = 5.0)
      : window_us_(static_cast<std::int64_t>(window_s * 1e6)),
        min_step_us_(static_cast<std::int64_t>(1e6 / rate_hz)) {}

  // Adds a sample (NaN: a gap, e.g. the camera is offline). Samples closer than 1/rate_hz
  // to the previous one are ignored; samples older than the window are forgotten.
  void add(const std::string& key, std::int64_t time_us, double value);
  // [[time_us, value or null], ...], oldest first; [] for an unknown key.
  nlohmann::json toJson(const std::string& key) const;
  std::size_t size(const std::string& key) const;

 private:
  std::int64_t window_us_;
  std::int64_t min_step_us_;
  std::map<std::string, std::deque<std::pair<std::int64_t, double>>> series_;
};

}  // namespace roomcast::http

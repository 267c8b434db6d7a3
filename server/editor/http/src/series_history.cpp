#include "roomcast/http/series_history.hpp"

#include <cmath>

namespace roomcast::http {

void SeriesHistory::add(const std::string& key, std::int64_t time_us, double value) {
  auto& series = series_[key];
  if (!series.empty() && time_us - series.back().first < min_step_us_) return;
  series.emplace_back(time_us, value);
  while (!series.empty() && series.front().first < time_us - window_us_) series.pop_front();
}

nlohmann::json SeriesHistory::toJson(const std::string& key) const {
  nlohmann::json out = nlohmann::json::array();
  const auto it = series_.find(key);
  if (it == series_.end()) return out;
  for (const auto& [t, v] : it->second) {
    out.push_back({t, std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr)});
  }
  return out;
}

std::size_t SeriesHistory::size(const std::string& key) const {
  const auto it = series_.find(key);
  return it == series_.end() ? 0 : it->second.size();
}

}  // namespace roomcast::http

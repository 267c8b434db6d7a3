#include "roomcast/input/latency_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace roomcast::input {

LatencyRecorder::LatencyRecorder(std::size_t window) : samples_(std::max<std::size_t>(window, 1)) {}

void LatencyRecorder::record(double latency_us) {
  samples_[next_] = latency_us;
  next_ = (next_ + 1) % samples_.size();
  filled_ = std::min(filled_ + 1, samples_.size());
  ++total_;
}

void LatencyRecorder::clear() {
  next_ = filled_ = 0;
  total_ = 0;
}

double percentile(std::vector<double> samples, double q) {
  if (samples.empty()) return 0;
  std::sort(samples.begin(), samples.end());
  const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(samples.size()));
  const std::size_t i = rank < 1 ? 0 : static_cast<std::size_t>(rank) - 1;
  return samples[std::min(i, samples.size() - 1)];
}

LatencySummary LatencyRecorder::summary() const {
  LatencySummary s;
  if (filled_ == 0) return s;
  std::vector<double> v(samples_.begin(), samples_.begin() + static_cast<long>(filled_));
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double rank = std::ceil(q * static_cast<double>(v.size()));
    const std::size_t i = rank < 1 ? 0 : static_cast<std::size_t>(rank) - 1;
    return v[std::min(i, v.size() - 1)];
  };
  s.count = v.size();
  s.p50_us = at(0.50);
  s.p90_us = at(0.90);
  s.p99_us = at(0.99);
  s.max_us = v.back();
  s.mean_us = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

}  // namespace roomcast::input

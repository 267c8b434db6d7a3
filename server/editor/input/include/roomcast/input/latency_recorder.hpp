#pragma once
// LatencyRecorder: keeps the most recent N latency samples (microseconds) and summarises
// them as percentiles on demand. Recording is O(1) and allocation-free; summary() sorts a
// copy. Used for "motion vector received -> injected" inside MouseService, and by the
// editor/eval tools for end-to-end figures. Not thread-safe (the owner serialises).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace roomcast::input {

struct LatencySummary {
  std::uint64_t count = 0;  // samples in the window
  double p50_us = 0;
  double p90_us = 0;
  double p99_us = 0;
  double max_us = 0;
  double mean_us = 0;
};

class LatencyRecorder {
 public:
  explicit LatencyRecorder(std::size_t window = 4096);
  void record(double latency_us);
  LatencySummary summary() const;
  void clear();
  std::uint64_t total() const { return total_; }

 private:
  std::vector<double> samples_;
  std::size_t next_ = 0;
  std::size_t filled_ = 0;
  std::uint64_t total_ = 0;
};

// Nearest-rank percentile (q in [0, 1]) of unsorted samples; 0 for none.
double percentile(std::vector<double> samples, double q);

}  // namespace roomcast::input

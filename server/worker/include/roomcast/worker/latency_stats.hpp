#pragma once
// Latency samples (microseconds) and their percentiles, plus the CPU time of the calling
// thread and of the process, for the worker's --stats-file and the measurement tools.
// LatencyStats is thread-safe (one writer thread, readers at any time); it keeps at most
// max_samples (then every new sample replaces a random old one, a uniform reservoir).

#include <cstdint>
#include <mutex>
#include <random>
#include <vector>

namespace roomcast::worker {

class LatencyStats {
 public:
  explicit LatencyStats(std::size_t max_samples = 1u << 18) : max_samples_(max_samples) {}
  void add(std::int64_t us);
  std::uint64_t count() const;
  // p in [0, 100]; 0 without samples.
  double percentileUs(double p) const;
  double meanUs() const;

 private:
  std::size_t max_samples_;
  mutable std::mutex mutex_;
  std::vector<std::int64_t> samples_;
  std::uint64_t count_ = 0;
  double sum_ = 0;
  std::mt19937_64 rng_{42};
};

// CPU seconds (user + system) of the calling thread.
double threadCpuSeconds();
// CPU seconds (user + system) of the whole process.
double processCpuSeconds();

}  // namespace roomcast::worker

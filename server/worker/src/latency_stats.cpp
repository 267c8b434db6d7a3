#include "roomcast/worker/latency_stats.hpp"

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cmath>

namespace roomcast::worker {

void LatencyStats::add(std::int64_t us) {
  std::lock_guard lock(mutex_);
  ++count_;
  sum_ += static_cast<double>(us);
  if (samples_.size() < max_samples_) {
    samples_.push_back(us);
  } else {
    std::uniform_int_distribution<std::uint64_t> pick(0, count_ - 1);
    const auto i = pick(rng_);
    if (i < samples_.size()) samples_[i] = us;
  }
}

std::uint64_t LatencyStats::count() const {
  std::lock_guard lock(mutex_);
  return count_;
}

double LatencyStats::percentileUs(double p) const {
  std::vector<std::int64_t> s;
  {
    std::lock_guard lock(mutex_);
    s = samples_;
  }
  if (s.empty()) return 0;
  std::sort(s.begin(), s.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(s.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank));
  const auto hi = std::min(lo + 1, s.size() - 1);
  const double f = rank - static_cast<double>(lo);
  return static_cast<double>(s[lo]) * (1 - f) + static_cast<double>(s[hi]) * f;
}

double LatencyStats::meanUs() const {
  std::lock_guard lock(mutex_);
  return count_ ? sum_ / static_cast<double>(count_) : 0;
}

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}

double processCpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

}  // namespace roomcast::worker

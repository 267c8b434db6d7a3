#pragma once
// PrometheusText builds a /metrics page in the Prometheus text exposition format 0.0.4:
// one `# HELP` and `# TYPE` per metric family (emitted once however many labelled samples
// it has), samples in the order they were added, label values escaped. Histogram is a
// fixed-bucket histogram that any thread may observe() into without a lock (atomics).
// Names are used as given: roomcast metrics start with `roomcast_` by convention.
// Lifecycle: PrometheusText is a one-shot builder (one per scrape, one thread);
// Histogram lives as long as its owner and is thread-safe.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace roomcast::http {

using Labels = std::vector<std::pair<std::string, std::string>>;

class Histogram {
 public:
  struct Snapshot {
    std::vector<double> upper_bounds;    // ascending, without +Inf
    std::vector<std::uint64_t> buckets;  // cumulative counts, one per bound, then +Inf
    double sum = 0;
    std::uint64_t count = 0;
  };

  explicit Histogram(std::vector<double> upper_bounds);
  // Bounds for latencies in seconds: 1 ms .. 2.5 s.
  static std::vector<double> latencyBoundsS();

  void observe(double value);
  Snapshot snapshot() const;

 private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> counts_;  // per bucket (not cumulative)
  std::atomic<double> sum_{0};
  std::atomic<std::uint64_t> count_{0};
};

class PrometheusText {
 public:
  void counter(const std::string& name, const std::string& help, double value,
               const Labels& labels = {});
  void gauge(const std::string& name, const std::string& help, double value,
             const Labels& labels = {});
  void histogram(const std::string& name, const std::string& help,
                 const Histogram::Snapshot& snapshot, const Labels& labels = {});
  const std::string& str() const { return text_; }

  static bool validName(const std::string& name);
  static std::string formatValue(double value);

 private:
  // Writes HELP/TYPE the first time a family is seen. False when `name` is invalid.
  bool family(const std::string& name, const std::string& help, const char* type);
  void sample(const std::string& name, const Labels& labels, double value);

  std::string text_;
  std::vector<std::string> families_;
};

}  // namespace roomcast::http

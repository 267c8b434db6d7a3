#include "roomcast/http/prometheus_text.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace roomcast::http {

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)),
      counts_(new std::atomic<std::uint64_t>[bounds_.size() + 1]) {
  std::sort(bounds_.begin(), bounds_.end());
  for (std::size_t i = 0; i <= bounds_.size(); ++i) counts_[i].store(0);
}

std::vector<double> Histogram::latencyBoundsS() {
  return {0.001, 0.002, 0.005, 0.01, 0.02, 0.033, 0.05, 0.075, 0.1, 0.25, 0.5, 1.0, 2.5};
}

void Histogram::observe(double value) {
  const auto it = std::lower_bound(bounds_.begin(), bounds_.end(), value);
  counts_[static_cast<std::size_t>(it - bounds_.begin())].fetch_add(1, std::memory_order_relaxed);
  sum_.fetch_add(value, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
}

Histogram::Snapshot Histogram::snapshot() const {
  Snapshot s;
  s.upper_bounds = bounds_;
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i <= bounds_.size(); ++i) {
    cumulative += counts_[i].load(std::memory_order_relaxed);
    s.buckets.push_back(cumulative);
  }
  s.sum = sum_.load(std::memory_order_relaxed);
  // The +Inf bucket and _count must agree for a scraper: use the cumulative total.
  s.count = cumulative;
  return s;
}

bool PrometheusText::validName(const std::string& name) {
  if (name.empty()) return false;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
    const bool digit = c >= '0' && c <= '9';
    if (!(alpha || (i > 0 && digit))) return false;
  }
  return true;
}

std::string PrometheusText::formatValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  if (value == std::floor(value) && std::fabs(value) < 1e15) {
    return fmt::format("{}", static_cast<long long>(value));
  }
  return fmt::format("{}", value);
}

static std::string escapeLabelValue(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

static std::string escapeHelp(const std::string& help) {
  std::string out;
  for (char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

bool PrometheusText::family(const std::string& name, const std::string& help, const char* type) {
  if (!validName(name)) return false;
  if (std::find(families_.begin(), families_.end(), name) == families_.end()) {
    families_.push_back(name);
    text_ += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, escapeHelp(help), name, type);
  }
  return true;
}

void PrometheusText::sample(const std::string& name, const Labels& labels, double value) {
  text_ += name;
  if (!labels.empty()) {
    text_ += '{';
    bool first = true;
    for (const auto& [key, val] : labels) {
      if (!validName(key)) continue;
      if (!first) text_ += ',';
      first = false;
      text_ += fmt::format("{}=\"{}\"", key, escapeLabelValue(val));
    }
    text_ += '}';
  }
  text_ += ' ';
  text_ += formatValue(value);
  text_ += '\n';
}

void PrometheusText::counter(const std::string& name, const std::string& help, double value,
                             const Labels& labels) {
  if (family(name, help, "counter")) sample(name, labels, value);
}

void PrometheusText::gauge(const std::string& name, const std::string& help, double value,
                           const Labels& labels) {
  if (family(name, help, "gauge")) sample(name, labels, value);
}

void PrometheusText::histogram(const std::string& name, const std::string& help,
                               const Histogram::Snapshot& snapshot, const Labels& labels) {
  if (!family(name, help, "histogram")) return;
  for (std::size_t i = 0; i < snapshot.buckets.size(); ++i) {
    Labels with_le = labels;
    with_le.emplace_back("le", i < snapshot.upper_bounds.size()
                                   ? formatValue(snapshot.upper_bounds[i])
                                   : std::string("+Inf"));
    sample(name + "_bucket", with_le, static_cast<double>(snapshot.buckets[i]));
  }
  sample(name + "_sum", labels, snapshot.sum);
  sample(name + "_count", labels, static_cast<double>(snapshot.count));
}

}  // namespace roomcast::http

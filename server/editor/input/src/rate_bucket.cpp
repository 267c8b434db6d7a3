#include "roomcast/input/rate_bucket.hpp"

#include <algorithm>

namespace roomcast::input {

RateBucket::RateBucket(double rate_per_s, double capacity)
    : rate_(std::max(0.0, rate_per_s)), capacity_(std::max(0.0, capacity)), tokens_(capacity_) {}

double RateBucket::available(std::int64_t now_us) {
  if (!started_) {
    started_ = true;
    last_us_ = now_us;
  } else if (now_us > last_us_) {
    tokens_ = std::min(capacity_, tokens_ + rate_ * static_cast<double>(now_us - last_us_) * 1e-6);
    last_us_ = now_us;
  }
  return tokens_;
}

void RateBucket::take(double amount) {
  tokens_ = std::max(0.0, tokens_ - std::max(0.0, amount));
}

int RateBucket::takeWhole(int want, std::int64_t now_us) {
  if (want <= 0) return 0;
  const int n = std::min(want, static_cast<int>(available(now_us)));
  take(n);
  return n;
}

}  // namespace roomcast::input

#pragma once
// RateBucket: a token bucket on the editor's monotonic clock. It holds up to `capacity`
// tokens, refills at `rate_per_s` tokens per second of the times it is given (never from a
// peer's own timestamps), and starts full. The MouseService bounds the pointer's path length
// (pixels), button presses and wheel steps per editor second with one each: whatever a handheld
// stamps on its vectors and however fast it sends them, over any T seconds at most
// rate_per_s * T + capacity tokens are taken. Pure computation; times are passed in (so tests
// inject them); a time earlier than the newest one seen refills nothing. Not thread-safe (one
// owner).
#include <cstdint>

namespace roomcast::input {

class RateBucket {
 public:
  RateBucket(double rate_per_s, double capacity);

  // Tokens available at `now_us` (refilled up to then).
  double available(std::int64_t now_us);
  // Takes `amount` tokens (at most what is available after available()).
  void take(double amount);
  // Takes up to `want` whole tokens at `now_us`; returns how many it took.
  int takeWhole(int want, std::int64_t now_us);

  double rate() const { return rate_; }
  double capacity() const { return capacity_; }

 private:
  double rate_;
  double capacity_;
  double tokens_;
  std::int64_t last_us_ = 0;
  bool started_ = false;
};

}  // namespace roomcast::input

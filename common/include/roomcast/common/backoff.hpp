#pragma once
// Reconnect delays of the clients of the editor (workers, handhelds): exponential growth from
// initial_s by `factor` up to max_s, each delay shortened by a random fraction up to `jitter`
// so that many clients that lost the same editor do not reconnect in lock step. reset() after
// a connection got going. Pure computation with its own seeded generator; one thread (the
// network thread) uses it.

#include <cstdint>
#include <random>

namespace roomcast {

class Backoff {
 public:
  struct Params {
    double initial_s = 0.2;
    double max_s = 3.0;  // an editor back after a restart finds its workers within ~3 s
    double factor = 2.0;
    double jitter = 0.5;  // delay in [d (1 - jitter), d]
  };

  explicit Backoff(Params params, std::uint64_t seed = std::random_device{}());

  double nextDelayS();
  void reset() { attempts_ = 0; }
  int attempts() const { return attempts_; }

 private:
  Params params_;
  std::mt19937_64 rng_;
  int attempts_ = 0;
};

}  // namespace roomcast

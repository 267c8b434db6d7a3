#include "roomcast/common/backoff.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast {

Backoff::Backoff(Params params, std::uint64_t seed) : params_(params), rng_(seed) {
  params_.initial_s = std::max(params_.initial_s, 0.001);
  params_.max_s = std::max(params_.max_s, params_.initial_s);
  params_.factor = std::max(params_.factor, 1.0);
  params_.jitter = std::clamp(params_.jitter, 0.0, 1.0);
}

double Backoff::nextDelayS() {
  const double base = std::min(
      params_.max_s, params_.initial_s * std::pow(params_.factor, std::min(attempts_, 60)));
  ++attempts_;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return base * (1.0 - params_.jitter * u(rng_));
}

}  // namespace roomcast

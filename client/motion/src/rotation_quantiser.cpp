#include "roomcast/motion/rotation_quantiser.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::motion {

int RotationQuantiser::update(double angle_deg) {
  const int max_level = std::max(0, (params_.levels - 1) / 2);
  const double step = params_.step_deg;
  if (!(step > 0.0) || !std::isfinite(angle_deg)) return level_;
  // Move one level at a time while the angle is beyond the current interval plus the margin,
  // so a large jump still lands on the right level within one call.
  while (level_ < max_level && angle_deg > (level_ + 0.5) * step + params_.hysteresis_deg) ++level_;
  while (level_ > -max_level && angle_deg < (level_ - 0.5) * step - params_.hysteresis_deg)
    --level_;
  return level_;
}

}  // namespace roomcast::motion

#pragma once
// Rotation levels for games (Lam & Wong's skier faces one of 7 directions): the absolute
// angle is mapped to an integer level in [-(levels-1)/2, (levels-1)/2], level k centred on
// k * step_deg. The level changes only when the angle leaves the current level's interval
// by more than hysteresis_deg, so a small rotation or a small tracking error never toggles
// it. Pure state machine; one instance per tracked device, not thread-safe.
namespace roomcast::motion {

struct RotationLevelParams {
  int levels = 7;
  double step_deg = 15.0;
  double hysteresis_deg = 3.0;
};

class RotationQuantiser {
 public:
  explicit RotationQuantiser(RotationLevelParams params = {}) : params_(params) {}

  // Feeds the current absolute angle (degrees) and returns the level.
  int update(double angle_deg);
  int level() const { return level_; }
  void reset() { level_ = 0; }

 private:
  RotationLevelParams params_;
  int level_ = 0;
};

}  // namespace roomcast::motion

#pragma once
// PointerFilter: turns a handheld motion vector (camera pixels moved during dt) into whole
// screen pixels to inject, in three steps. (1) Direction: invert_x/y (the image moves
// opposite to the camera). (2) Speed curve: |v_out| = gain * ref * (|v_in| / ref)^exponent,
// so slow hand motion is fine-grained and fast motion crosses the screen. (3) Safety envelope
// (the saturating filter of Matsumoto/Heinzmann/Zelinsky, applied to the pointer): the
// injected velocity is the safe velocity closest to the desired one, where safe means within
// max_accel*dt of the segment from rest to the previous velocity (braking toward rest is
// always allowed, speeding up or turning is limited) and no faster than max_speed. Whole
// pixels are injected; the sub-pixel remainder is carried to the next step so slow motion
// is not lost. reset() stops: velocity and remainder drop to zero. Pure computation, no
// clock: the caller supplies dt. Not thread-safe (one owner).
#include "roomcast/common/room_config.hpp"

namespace roomcast::input {

class PointerFilter {
 public:
  struct Params {
    double gain = 4.0;                    // pointer px per camera px at the reference speed
    double accel_exponent = 1.3;          // 1 = linear
    double accel_ref_speed_px_s = 100.0;  // camera px/s where the curve's gain equals `gain`
    double max_speed_px_s = 4000.0;       // screen px/s
    double max_accel_px_s2 = 40000.0;     // screen px/s^2
    bool invert_x = true;
    bool invert_y = true;

    static Params fromConfig(const MouseSection& mouse);
  };

  struct Output {
    int dx_px = 0;  // whole screen pixels to inject now
    int dy_px = 0;
    double vx_px_s = 0;  // velocity after the envelope (screen px/s)
    double vy_px_s = 0;
    double desired_px_s = 0;  // speed the curve asked for, before the envelope
    bool speed_clipped = false;
    bool accel_clipped = false;
  };

  PointerFilter();
  explicit PointerFilter(Params params);

  // dx, dy: camera pixels moved during dt_s (> 0; callers clamp it).
  Output step(double dx_cam_px, double dy_cam_px, double dt_s);
  void reset();

  // The curve alone: desired screen speed for a camera speed (both px/s, >= 0).
  double curveSpeed(double camera_speed_px_s) const;

  const Params& params() const { return params_; }
  double vx() const { return vx_; }
  double vy() const { return vy_; }

 private:
  Params params_;
  double vx_ = 0, vy_ = 0;        // last injected velocity, screen px/s
  double rem_x_ = 0, rem_y_ = 0;  // sub-pixel remainder, screen px
};

}  // namespace roomcast::input

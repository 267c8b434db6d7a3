#include "roomcast/input/pointer_filter.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::input {

PointerFilter::Params PointerFilter::Params::fromConfig(const MouseSection& m) {
  Params p;
  p.gain = m.gain;
  p.accel_exponent = m.accel_exponent;
  p.accel_ref_speed_px_s = m.accel_ref_speed_px_s;
  p.max_speed_px_s = m.max_speed_px_s;
  p.max_accel_px_s2 = m.max_accel_px_s2;
  p.invert_x = m.invert_x;
  p.invert_y = m.invert_y;
  return p;
}

PointerFilter::PointerFilter() : PointerFilter(Params{}) {}

PointerFilter::PointerFilter(Params params) : params_(params) {}

double PointerFilter::curveSpeed(double camera_speed_px_s) const {
  if (camera_speed_px_s <= 0) return 0;
  const double ref = params_.accel_ref_speed_px_s;
  return params_.gain * ref * std::pow(camera_speed_px_s / ref, params_.accel_exponent);
}

PointerFilter::Output PointerFilter::step(double dx_cam_px, double dy_cam_px, double dt_s) {
  Output out;
  if (!(dt_s > 0)) return out;

  // (1) direction, (2) speed curve along the vector's direction.
  double ix = (params_.invert_x ? -dx_cam_px : dx_cam_px) / dt_s;
  double iy = (params_.invert_y ? -dy_cam_px : dy_cam_px) / dt_s;
  const double in_speed = std::hypot(ix, iy);
  double wx = 0, wy = 0;
  if (in_speed > 0) {
    const double s = curveSpeed(in_speed) / in_speed;
    wx = ix * s;
    wy = iy * s;
  }
  out.desired_px_s = std::hypot(wx, wy);

  // (3a) acceleration: project the desired velocity onto the capsule {c + w : c on the
  // segment [0, v_prev], |w| <= max_accel * dt} (convex, contains rest).
  const double r = params_.max_accel_px_s2 * dt_s;
  const double pv2 = vx_ * vx_ + vy_ * vy_;
  double t = pv2 > 0 ? std::clamp((wx * vx_ + wy * vy_) / pv2, 0.0, 1.0) : 0.0;
  const double cx = t * vx_, cy = t * vy_;
  double ex = wx - cx, ey = wy - cy;
  const double e = std::hypot(ex, ey);
  double ux = wx, uy = wy;
  if (e > r) {
    ux = cx + ex * (r / e);
    uy = cy + ey * (r / e);
    out.accel_clipped = true;
  }
  // (3b) speed: scale into the disk of radius max_speed (the closest point of a disk).
  const double u = std::hypot(ux, uy);
  if (u > params_.max_speed_px_s) {
    ux *= params_.max_speed_px_s / u;
    uy *= params_.max_speed_px_s / u;
    out.speed_clipped = true;
  }
  vx_ = ux;
  vy_ = uy;
  out.vx_px_s = ux;
  out.vy_px_s = uy;

  // Whole pixels now, the rest later.
  rem_x_ += ux * dt_s;
  rem_y_ += uy * dt_s;
  const double qx = std::round(rem_x_), qy = std::round(rem_y_);
  rem_x_ -= qx;
  rem_y_ -= qy;
  out.dx_px = static_cast<int>(qx);
  out.dy_px = static_cast<int>(qy);
  return out;
}

void PointerFilter::reset() {
  vx_ = vy_ = 0;
  rem_x_ = rem_y_ = 0;
}

}  // namespace roomcast::input

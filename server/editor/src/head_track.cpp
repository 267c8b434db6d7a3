#include "roomcast/editor/head_track.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::editor {

void HeadTrack::propagate(Axis& a, double dt, double q) {
  // x' = F x, P' = F P F^T + Q for F = [1 dt; 0 1], Q the white-acceleration noise.
  a.p += a.v * dt;
  const double ppp = a.ppp + 2 * dt * a.ppv + dt * dt * a.pvv;
  const double ppv = a.ppv + dt * a.pvv;
  a.ppp = ppp + q * dt * dt * dt * dt / 4;
  a.ppv = ppv + q * dt * dt * dt / 2;
  a.pvv += q * dt * dt;
}

bool HeadTrack::update(std::int64_t time_us, const cv::Vec3d& point_m, double sigma_m) {
  if (!std::isfinite(point_m[0]) || !std::isfinite(point_m[1]) || !std::isfinite(point_m[2]) ||
      !(sigma_m > 0))
    return false;
  const double r = sigma_m * sigma_m;
  if (!alive(time_us)) {
    for (int k = 0; k < 3; ++k) axis_[k] = Axis{point_m[k], 0, r, 0, 1.0};
    started_ = true;
    last_us_ = time_us;
    ++updates_;
    return true;
  }
  if (time_us < last_us_) return false;
  const double dt = static_cast<double>(time_us - last_us_) * 1e-6;
  const double q = params_.accel_sigma_m_s2 * params_.accel_sigma_m_s2;
  for (int k = 0; k < 3; ++k) {
    Axis& a = axis_[k];
    propagate(a, dt, q);
    const double s = a.ppp + r;  // innovation variance
    const double kp = a.ppp / s, kv = a.ppv / s;
    const double innovation = point_m[k] - a.p;
    a.p += kp * innovation;
    a.v += kv * innovation;
    a.v = std::clamp(a.v, -params_.max_speed_m_s, params_.max_speed_m_s);
    const double ppp = (1 - kp) * a.ppp, ppv = (1 - kp) * a.ppv, pvv = a.pvv - kv * a.ppv;
    a.ppp = ppp;
    a.ppv = ppv;
    a.pvv = std::max(pvv, 1e-9);
  }
  last_us_ = time_us;
  ++updates_;
  return true;
}

bool HeadTrack::alive(std::int64_t time_us) const {
  return started_ && static_cast<double>(time_us - last_us_) * 1e-6 <= params_.timeout_s;
}

std::optional<cv::Vec3d> HeadTrack::predict(std::int64_t time_us) const {
  if (!alive(time_us)) return std::nullopt;
  const double dt =
      std::clamp(static_cast<double>(time_us - last_us_) * 1e-6, 0.0, params_.max_coast_s);
  return cv::Vec3d(axis_[0].p + axis_[0].v * dt, axis_[1].p + axis_[1].v * dt,
                   axis_[2].p + axis_[2].v * dt);
}

double HeadTrack::positionSigma(std::int64_t time_us) const {
  const double dt = std::max(0.0, static_cast<double>(time_us - last_us_) * 1e-6);
  const double q = params_.accel_sigma_m_s2 * params_.accel_sigma_m_s2;
  double worst = 0;
  for (const Axis& a0 : axis_) {
    Axis a = a0;
    propagate(a, dt, q);
    worst = std::max(worst, a.ppp);
  }
  return std::sqrt(worst);
}

}  // namespace roomcast::editor

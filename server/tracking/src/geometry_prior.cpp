#include "roomcast/tracking/geometry_prior.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace roomcast::tracking {

GeometryPrior::GeometryPrior(CameraModel camera, HeadGeometry geometry)
    : camera_(std::move(camera)),
      geometry_(geometry),
      centre_(camera_.centre()),
      ray_(camera_.R.t() * camera_.K.inv()) {
  box_min_ = {geometry_.floor_area_m[0], geometry_.floor_area_m[1], geometry_.head_height_m[0]};
  box_max_ = {geometry_.floor_area_m[2], geometry_.floor_area_m[3], geometry_.head_height_m[1]};
}

double GeometryPrior::distanceM(const Ellipse& e) const {
  constexpr double kFar = std::numeric_limits<double>::infinity();
  if (!std::isfinite(e.x) || !std::isfinite(e.y) || !std::isfinite(e.hx) || !(e.hx > 0.5))
    return kFar;
  const cv::Point2d u =
      camera_.distortion.empty() ? cv::Point2d(e.x, e.y) : camera_.undistortPixel({e.x, e.y});
  // The world ray through the pixel, scaled so that its camera-frame z is 1: distance
  // along it is then the depth along the optical axis.
  const cv::Vec3d d = ray_ * cv::Vec3d(u.x, u.y, 1.0);
  const double axial = 1.0;
  const double f = camera_.K(0, 0);
  const double s0 = geometry_.head_radius_m[0] * f / e.hx / axial;  // depths, m
  const double s1 = geometry_.head_radius_m[1] * f / e.hx / axial;
  // Distance from C + s d to the box is convex in s: a ternary search on [s0, s1].
  auto dist = [&](double s) {
    double sq = 0;
    for (int k = 0; k < 3; ++k) {
      const double p = centre_[k] + s * d[k];
      const double out = std::max({box_min_[k] - p, 0.0, p - box_max_[k]});
      sq += out * out;
    }
    return sq;
  };
  double lo = s0, hi = s1;
  for (int it = 0; it < 40 && hi - lo > 1e-3; ++it) {
    const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
    if (dist(a) <= dist(b))
      hi = b;
    else
      lo = a;
  }
  return std::sqrt(std::min({dist(0.5 * (lo + hi)), dist(s0), dist(s1)}));
}

double GeometryPrior::logWeight(const Ellipse& e) const {
  const double d = distanceM(e);
  if (!std::isfinite(d)) return -1e6;
  const double u = d / geometry_.softness_m;
  return -0.5 * u * u;
}

}  // namespace roomcast::tracking

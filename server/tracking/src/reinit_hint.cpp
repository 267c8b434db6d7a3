#include "roomcast/tracking/reinit_hint.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace roomcast::tracking {
namespace {

bool finite(double v) {
  return std::isfinite(v);
}
bool validFraction(double f) {
  return finite(f) && f > 0 && f <= 1;
}
bool validAxes(cv::Size2d a) {
  return finite(a.width) && finite(a.height) && a.width >= 0 && a.height >= 0;
}

// Where the line a x + b y + c = 0 crosses the rectangle [0, w-1] x [0, h-1]; false when
// it misses it.
bool clipLine(double a, double b, double c, cv::Size size, cv::Point2d& p0, cv::Point2d& p1) {
  const double w = size.width - 1.0, h = size.height - 1.0;
  std::vector<cv::Point2d> pts;
  auto add = [&](double x, double y) {
    if (x >= -1e-9 && x <= w + 1e-9 && y >= -1e-9 && y <= h + 1e-9) pts.emplace_back(x, y);
  };
  if (std::abs(b) > 1e-12) {
    add(0, -c / b);
    add(w, -(a * w + c) / b);
  }
  if (std::abs(a) > 1e-12) {
    add(-c / a, 0);
    add(-(b * h + c) / a, h);
  }
  if (pts.empty()) return false;
  // The two points furthest apart (corners may appear twice).
  double best = -1;
  for (const auto& u : pts)
    for (const auto& v : pts) {
      const double d = (u.x - v.x) * (u.x - v.x) + (u.y - v.y) * (u.y - v.y);
      if (d > best) {
        best = d;
        p0 = u;
        p1 = v;
      }
    }
  return true;
}

}  // namespace

std::optional<ReinitHint> ReinitHint::line(double a, double b, double c, double sigma_px,
                                           double fraction, cv::Size2d axes) {
  if (!finite(a) || !finite(b) || !finite(c) || !finite(sigma_px) || sigma_px < 0 ||
      !validFraction(fraction) || !validAxes(axes))
    return std::nullopt;
  const double n = std::hypot(a, b);
  if (n < 1e-12) return std::nullopt;
  ReinitHint h;
  h.line_ = true;
  h.a_ = a / n;
  h.b_ = b / n;
  h.c_ = c / n;
  h.sigma_ = sigma_px;
  h.fraction_ = fraction;
  h.axes_ = axes;
  return h;
}

std::optional<ReinitHint> ReinitHint::point(cv::Point2d point, cv::Matx22d cov, double fraction,
                                            cv::Size2d axes) {
  if (!finite(point.x) || !finite(point.y) || !validFraction(fraction) || !validAxes(axes))
    return std::nullopt;
  for (int i = 0; i < 4; ++i)
    if (!finite(cov.val[i])) return std::nullopt;
  const double xx = cov(0, 0), yy = cov(1, 1), xy = 0.5 * (cov(0, 1) + cov(1, 0));
  if (xx < 0 || yy < 0 || xx * yy - xy * xy < -1e-9 * std::max(1.0, xx * yy)) return std::nullopt;
  // Cholesky factor of the (semi-definite) covariance: p + L z, z ~ N(0, I).
  ReinitHint h;
  h.line_ = false;
  h.point_ = point;
  h.l11_ = std::sqrt(xx);
  h.l21_ = h.l11_ > 1e-12 ? xy / h.l11_ : 0.0;
  h.l22_ = std::sqrt(std::max(0.0, yy - h.l21_ * h.l21_));
  h.fraction_ = fraction;
  h.axes_ = axes;
  return h;
}

bool ReinitHint::clipTo(cv::Size size) {
  if (line_) return clipLine(a_, b_, c_, size, p0_, p1_);
  // The point's distance to the image rectangle, against its spread and the head's size.
  const double dx = std::max({0.0, -point_.x, point_.x - (size.width - 1.0)});
  const double dy = std::max({0.0, -point_.y, point_.y - (size.height - 1.0)});
  const double xx = l11_ * l11_, yy = l21_ * l21_ + l22_ * l22_, xy = l11_ * l21_;
  const double big = 0.5 * (xx + yy) + std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  return std::hypot(dx, dy) <= 3 * std::sqrt(big) + std::max(axes_.width, axes_.height);
}

cv::Point2d ReinitHint::draw(cv::RNG& rng) const {
  if (line_) {
    const double t = rng.uniform(0.0, 1.0), d = rng.gaussian(sigma_);
    return {p0_.x + t * (p1_.x - p0_.x) + d * a_, p0_.y + t * (p1_.y - p0_.y) + d * b_};
  }
  const double z1 = rng.gaussian(1.0), z2 = rng.gaussian(1.0);
  return {point_.x + l11_ * z1, point_.y + l21_ * z1 + l22_ * z2};
}

bool ReinitHint::misses(const cv::Rect2d& box) const {
  const double cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  const double half = std::hypot(box.width, box.height) / 2;
  if (line_) return std::abs(a_ * cx + b_ * cy + c_) > 3 * sigma_ + half;
  const double xx = l11_ * l11_, yy = l21_ * l21_ + l22_ * l22_, xy = l11_ * l21_;
  const double big = 0.5 * (xx + yy) + std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  return std::hypot(cx - point_.x, cy - point_.y) > 3 * std::sqrt(big) + half;
}

}  // namespace roomcast::tracking

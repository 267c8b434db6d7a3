#include "scene/conic_silhouette.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::scene {

cv::Matx44d ellipsoidTransform(const cv::Vec3d& centre, const cv::Matx33d& axes,
                               const cv::Vec3d& semi) {
  cv::Matx44d T = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = axes(r, c) * semi[c];
    T(r, 3) = centre[r];
  }
  return T;
}

// The image of the dual quadric is the dual conic C* = P Q* P^T, whose centre is
// (C*13, C*23) / C*33 and whose tangents x = const solve C*11 - 2x C*13 + x^2 C*33 = 0.
bool conicEllipse(const CameraModel& cam, const cv::Matx44d& T, cv::Point2d& centre,
                  cv::Point2d& half) {
  const cv::Vec3d c(T(0, 3), T(1, 3), T(2, 3));
  const double extent = std::max({cv::norm(cv::Vec3d(T(0, 0), T(1, 0), T(2, 0))),
                                  cv::norm(cv::Vec3d(T(0, 1), T(1, 1), T(2, 1))),
                                  cv::norm(cv::Vec3d(T(0, 2), T(1, 2), T(2, 2)))});
  if ((cam.R * c + cam.t)[2] < extent + 0.02) return false;
  const cv::Matx44d Q = T * cv::Matx44d::diag({1, 1, 1, -1}) * T.t();
  const cv::Matx34d P = cam.projection();
  const cv::Matx33d C = P * Q * P.t();
  if (C(2, 2) > -1e-12) return false;
  const double wx = C(0, 2) * C(0, 2) - C(0, 0) * C(2, 2),
               wy = C(1, 2) * C(1, 2) - C(1, 1) * C(2, 2);
  if (wx <= 0 || wy <= 0) return false;
  centre = {C(0, 2) / C(2, 2), C(1, 2) / C(2, 2)};
  half = {std::sqrt(wx) / -C(2, 2), std::sqrt(wy) / -C(2, 2)};
  return true;
}

bool conicBox(const CameraModel& cam, const cv::Matx44d& T, cv::Rect2d& box) {
  cv::Point2d c, h;
  if (!conicEllipse(cam, T, c, h)) return false;
  if (cam.distortion.empty()) {
    box = cv::Rect2d(c.x - h.x, c.y - h.y, 2 * h.x, 2 * h.y);
    return true;
  }
  // With lens distortion: the box of the distorted box outline, with a margin.
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (int i = 0; i < 16; ++i) {
    const double s = (i % 4) / 3.0 * 2 - 1;
    const cv::Point2d e = i < 4    ? cv::Point2d(s, -1)
                          : i < 8  ? cv::Point2d(s, 1)
                          : i < 12 ? cv::Point2d(-1, s)
                                   : cv::Point2d(1, s);
    const cv::Point2d d = cam.distortPixel({c.x + e.x * h.x, c.y + e.y * h.y});
    x0 = std::min(x0, d.x);
    y0 = std::min(y0, d.y);
    x1 = std::max(x1, d.x);
    y1 = std::max(y1, d.y);
  }
  box = cv::Rect2d(x0 - 3, y0 - 3, x1 - x0 + 6, y1 - y0 + 6);
  return true;
}

cv::Rect primitiveRect(const CameraModel& cam, const Primitive& p) {
  const cv::Rect image(0, 0, cam.image_size.width, cam.image_size.height);
  cv::Rect2d box;
  if (!p.capsule) {
    if (!conicBox(cam, ellipsoidTransform(p.centre, p.axes, p.semi), box)) return image;
  } else {
    const cv::Vec3d r{p.radius, p.radius, p.radius};
    cv::Rect2d ba, bb;
    if (!conicBox(cam, ellipsoidTransform(p.a, cv::Matx33d::eye(), r), ba) ||
        !conicBox(cam, ellipsoidTransform(p.b, cv::Matx33d::eye(), r), bb))
      return image;
    box = ba | bb;
  }
  const cv::Rect r(
      cv::Point(static_cast<int>(std::floor(box.x)) - 1, static_cast<int>(std::floor(box.y)) - 1),
      cv::Point(static_cast<int>(std::ceil(box.x + box.width)) + 2,
                static_cast<int>(std::ceil(box.y + box.height)) + 2));
  return r & image;
}

}  // namespace roomcast::scene

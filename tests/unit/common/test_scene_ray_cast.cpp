// The synthetic classroom's ray-cast primitives and conic silhouettes (common/src/scene/)
// against brute force: the intersections against a fine march along the ray in double
// precision, the silhouette conic against the projections of densely sampled surface points,
// and a primitive's pixel rectangle against every pixel whose ray hits it (the render draws
// nothing outside that rectangle, so a rectangle too small would cut people off).
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "roomcast/common/camera.hpp"
#include "scene/conic_silhouette.hpp"
#include "scene/primitive.hpp"

using roomcast::CameraModel;
using roomcast::scene::Primitive;

namespace {

constexpr double kMarchStep = 1e-3;  // m
constexpr double kMarchFar = 12.0;   // m

cv::Matx33d randomRotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(u(rng), u(rng), u(rng)), R);
  return R;
}

Primitive ellipsoid(const cv::Vec3d& centre, const cv::Matx33d& axes, const cv::Vec3d& semi) {
  Primitive p;
  p.centre = centre;
  p.axes = axes;
  p.semi = semi;
  return p;
}

Primitive capsule(const cv::Vec3d& a, const cv::Vec3d& b, double radius) {
  Primitive p;
  p.capsule = true;
  p.a = a;
  p.b = b;
  p.centre = 0.5 * (a + b);
  p.radius = radius;
  return p;
}

// Signed distance-like function of the primitive: negative inside, zero on the surface.
double inside(const Primitive& p, const cv::Vec3d& x) {
  if (!p.capsule) {
    const cv::Vec3d l = p.axes.t() * (x - p.centre);
    const cv::Vec3d s(l[0] / p.semi[0], l[1] / p.semi[1], l[2] / p.semi[2]);
    return s.dot(s) - 1.0;
  }
  const cv::Vec3d ba = p.b - p.a, xa = x - p.a;
  const double h = std::clamp(xa.dot(ba) / ba.dot(ba), 0.0, 1.0);
  return cv::norm(xa - ba * h) - p.radius;
}

struct MarchResult {
  bool hit = false;
  double t = 0;
  double closest = 1e9;  // smallest |inside| seen on the way (small: a grazing ray)
};

// First t > 0 with f(o + t d) <= 0: a march in kMarchStep steps, then bisection.
MarchResult march(const std::function<double(const cv::Vec3d&)>& f, const cv::Vec3d& o,
                  const cv::Vec3d& d) {
  MarchResult r;
  double prev = 0;
  for (double t = 0; t < kMarchFar; t += kMarchStep) {
    const double v = f(o + d * t);
    r.closest = std::min(r.closest, std::abs(v));
    if (v <= 0) {
      double lo = prev, hi = t;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (f(o + d * mid) <= 0 ? hi : lo) = mid;
      }
      r.hit = true;
      r.t = hi;
      return r;
    }
    prev = t;
  }
  return r;
}

// Rays from o towards random points around the primitive (`around` draws them, so that
// about half the rays hit), compared with the brute-force march. Grazing rays (the march
// passes within `graze` of the surface without entering) are skipped: there float and double
// may rightly disagree.
void expectIntersectionsMatchTheMarch(const Primitive& p, const cv::Vec3d& o,
                                      const std::function<cv::Vec3d()>& around, double graze) {
  const roomcast::scene::PreparedPrimitive q = roomcast::scene::prepare(p, o);
  int hits = 0, misses = 0;
  for (int i = 0; i < 300; ++i) {
    const cv::Vec3d d = cv::normalize(around() - o);
    const MarchResult m = march([&](const cv::Vec3d& x) { return inside(p, x); }, o, d);
    if (!m.hit && m.closest < graze) continue;
    const float t = roomcast::scene::intersect(q, cv::Vec3f(d));
    if (m.hit) {
      ++hits;
      ASSERT_NE(t, roomcast::scene::kFar) << "ray " << i << " should hit at " << m.t;
      // Within a millimetre at 2-3 m (float; the capsule's formula cancels digits): a pixel
      // there spans about 5 mm.
      EXPECT_NEAR(t, m.t, 1e-3) << "ray " << i;
    } else {
      ++misses;
      EXPECT_EQ(t, roomcast::scene::kFar) << "ray " << i << " should miss";
    }
  }
  EXPECT_GT(hits, 60);
  EXPECT_GT(misses, 60);
}

TEST(SceneRayCast, EllipsoidIntersectionMatchesABruteForceMarch) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    const cv::Vec3d semi(0.05 + 0.03 * k, 0.1, 0.3 - 0.03 * k);
    const cv::Matx33d R = randomRotation(rng);
    const Primitive p = ellipsoid({4.0, 2.0, 1.2}, R, semi);
    const cv::Vec3d o(4.0 + 2.5 * std::cos(k), 2.0 + 2.5 * std::sin(k), 2.1);
    expectIntersectionsMatchTheMarch(
        p, o,
        [&] {
          return p.centre + R * cv::Vec3d(semi[0] * u(rng), semi[1] * u(rng), semi[2] * u(rng));
        },
        2e-3);
  }
}

TEST(SceneRayCast, CapsuleIntersectionMatchesABruteForceMarch) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    const cv::Matx33d R = randomRotation(rng);
    const cv::Vec3d axis(R(0, 0), R(1, 0), R(2, 0)), e1(R(0, 1), R(1, 1), R(2, 1)),
        e2(R(0, 2), R(1, 2), R(2, 2));
    const cv::Vec3d c(4.0, 2.0, 1.0);
    const double half_length = 0.05 + 0.06 * k, r = 0.06;  // from nearly a sphere to a limb
    const Primitive p = capsule(c - axis * half_length, c + axis * half_length, r);
    const cv::Vec3d o(4.0 + 3.0 * std::cos(2 * k), 2.0 + 3.0 * std::sin(2 * k), 2.0);
    expectIntersectionsMatchTheMarch(
        p, o,
        [&] { return c + axis * ((half_length + r) * u(rng)) + (e1 * u(rng) + e2 * u(rng)) * r; },
        2e-4);
  }
}

TEST(SceneRayCast, BoxSlabTestMatchesABruteForceMarch) {
  const roomcast::scene::Box box{{1.0, 3.2, 0.71}, {2.5, 3.8, 0.75}, {120, 160, 192}};
  auto in_box = [&](const cv::Vec3d& x) {
    double v = -1e9;
    for (int i = 0; i < 3; ++i) v = std::max({v, box.lo[i] - x[i], x[i] - box.hi[i]});
    return v;
  };
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(0.8, 2.7), uy(3.0, 4.0), uz(0.6, 0.85);
  const cv::Vec3d o(1.7, 5.8, 2.2);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const cv::Vec3d d = cv::normalize(cv::Vec3d(ux(rng), uy(rng), uz(rng)) - o);
    const MarchResult m = march(in_box, o, d);
    if (!m.hit && m.closest < 1e-3) continue;
    double t = -1;
    cv::Vec3d n;
    const bool hit = roomcast::scene::hitBox(box, o, d, t, n);
    ASSERT_EQ(hit, m.hit) << "ray " << i;
    if (!hit) continue;
    ++hits;
    EXPECT_NEAR(t, m.t, 1e-9) << "ray " << i;
    // The normal is the face's outward normal, against the ray.
    EXPECT_DOUBLE_EQ(cv::norm(n), 1.0);
    EXPECT_LT(n.dot(d), 0);
    const cv::Vec3d q = o + d * t;
    for (int a = 0; a < 3; ++a)
      if (n[a] != 0) {
        EXPECT_NEAR(q[a], n[a] > 0 ? box.hi[a] : box.lo[a], 1e-9);
      }
  }
  EXPECT_GT(hits, 50);
  // A ray that starts inside the box does not hit it.
  double t;
  cv::Vec3d n;
  EXPECT_FALSE(roomcast::scene::hitBox(box, {1.5, 3.5, 0.73}, {0, 0, 1}, t, n));
}

// Ideal (undistorted) pinhole pixel of a world point.
cv::Point2d idealPixel(const CameraModel& c, const cv::Vec3d& X) {
  const cv::Vec3d x = c.projection() * cv::Vec4d(X[0], X[1], X[2], 1.0);
  return {x[0] / x[2], x[1] / x[2]};
}

// Surface points of the ellipsoid T(unit sphere), on a fine grid of azimuth and elevation.
std::vector<cv::Vec3d> surfacePoints(const cv::Matx44d& T) {
  std::vector<cv::Vec3d> out;
  const int n_az = 720, n_el = 360;
  for (int i = 0; i < n_az; ++i) {
    const double az = 2 * CV_PI * i / n_az;
    for (int j = 0; j <= n_el; ++j) {
      const double el = CV_PI * j / n_el - CV_PI / 2;
      const cv::Vec4d s(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el), 1);
      const cv::Vec4d x = T * s;
      out.emplace_back(x[0], x[1], x[2]);
    }
  }
  return out;
}

TEST(SceneConicSilhouette, EllipseIsTheBoundingBoxOfTheProjectedSurface) {
  std::mt19937 rng(11);
  const std::vector<CameraModel> cams{
      roomcast::lookAtCamera("back", {4.0, 5.8, 2.2}, {4.0, 1.5, 1.3}, 62, {640, 480}),
      roomcast::lookAtCamera("side", {0.4, 3.6, 2.0}, {4.0, 1.5, 1.4}, 55, {640, 480}),
      roomcast::lookAtCamera("near", {3.2, 2.6, 1.7}, {4.0, 1.5, 1.4}, 80, {1280, 720})};
  for (const CameraModel& cam : cams) {
    for (int k = 0; k < 4; ++k) {
      SCOPED_TRACE(cam.id + " ellipsoid " + std::to_string(k));
      const cv::Vec3d centre(3.6 + 0.3 * k, 1.4 + 0.1 * k, 0.9 + 0.2 * k);
      const cv::Vec3d semi(0.078 + 0.03 * k, 0.098, 0.115 + 0.05 * k);
      const cv::Matx44d T = roomcast::scene::ellipsoidTransform(centre, randomRotation(rng), semi);
      cv::Point2d c, half;
      ASSERT_TRUE(roomcast::scene::conicEllipse(cam, T, c, half));
      double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
      for (const cv::Vec3d& X : surfacePoints(T)) {
        const cv::Point2d px = idealPixel(cam, X);
        x0 = std::min(x0, px.x);
        y0 = std::min(y0, px.y);
        x1 = std::max(x1, px.x);
        y1 = std::max(y1, px.y);
      }
      EXPECT_GT(half.x, 5.0);  // a real silhouette, not a point
      EXPECT_NEAR(c.x - half.x, x0, 0.01);
      EXPECT_NEAR(c.x + half.x, x1, 0.01);
      EXPECT_NEAR(c.y - half.y, y0, 0.01);
      EXPECT_NEAR(c.y + half.y, y1, 0.01);
    }
  }
}

TEST(SceneConicSilhouette, NoEllipseForAnEllipsoidBehindOrAroundTheCamera) {
  const CameraModel cam =
      roomcast::lookAtCamera("cam", {4.0, 5.8, 2.2}, {4.0, 1.5, 1.3}, 62, {640, 480});
  const cv::Matx33d eye = cv::Matx33d::eye();
  cv::Point2d c, half;
  EXPECT_FALSE(roomcast::scene::conicEllipse(
      cam, roomcast::scene::ellipsoidTransform({4.0, 7.0, 2.2}, eye, {0.1, 0.1, 0.1}), c, half));
  EXPECT_FALSE(roomcast::scene::conicEllipse(
      cam, roomcast::scene::ellipsoidTransform({4.0, 5.7, 2.2}, eye, {0.3, 0.3, 0.3}), c, half));
  cv::Rect2d box;
  EXPECT_FALSE(roomcast::scene::conicBox(
      cam, roomcast::scene::ellipsoidTransform({4.0, 7.0, 2.2}, eye, {0.1, 0.1, 0.1}), box));
}

// Every pixel whose ray hits the primitive lies in primitiveRect, with and without lens
// distortion; and the rectangle is tight (a few pixels beyond the hit pixels).
void expectRectHoldsEveryHitPixel(const CameraModel& cam, const Primitive& p) {
  const cv::Rect rect = roomcast::scene::primitiveRect(cam, p);
  const roomcast::scene::PreparedPrimitive q = roomcast::scene::prepare(p, cam.centre());
  int x0 = cam.image_size.width, y0 = cam.image_size.height, x1 = -1, y1 = -1;
  for (int v = 0; v < cam.image_size.height; ++v) {
    for (int u = 0; u < cam.image_size.width; ++u) {
      const cv::Vec3d d = cam.rayDirection({static_cast<double>(u), static_cast<double>(v)});
      if (roomcast::scene::intersect(q, cv::Vec3f(d)) == roomcast::scene::kFar) continue;
      ASSERT_TRUE(rect.contains({u, v})) << "pixel " << u << "," << v << " outside " << rect;
      x0 = std::min(x0, u);
      y0 = std::min(y0, v);
      x1 = std::max(x1, u);
      y1 = std::max(y1, v);
    }
  }
  ASSERT_GE(x1, x0) << "the primitive should be in view";
  const int slack = cam.distortion.empty() ? 3 : 8;
  EXPECT_LE(x0 - rect.x, slack);
  EXPECT_LE(y0 - rect.y, slack);
  EXPECT_LE(rect.x + rect.width - 1 - x1, slack);
  EXPECT_LE(rect.y + rect.height - 1 - y1, slack);
}

TEST(SceneConicSilhouette, PrimitiveRectHoldsEveryPixelThatSeesThePrimitive) {
  std::mt19937 rng(13);
  CameraModel plain =
      roomcast::lookAtCamera("plain", {0.4, 3.6, 2.0}, {4.0, 1.5, 1.4}, 55, {640, 480});
  CameraModel lens = plain;
  lens.id = "lens";
  lens.distortion = {-0.21, 0.08, 0.001, -0.0015, -0.01};
  const std::vector<Primitive> prims{
      ellipsoid({3.5, 1.6, 1.6}, randomRotation(rng), {0.078, 0.098, 0.115}),
      ellipsoid({2.0, 2.5, 1.0}, randomRotation(rng), {0.185, 0.115, 0.32}),
      capsule({3.2, 1.2, 0.9}, {3.25, 1.3, 0.1}, 0.068),  // a leg
      capsule({1.6, 2.0, 1.4}, {1.9, 1.7, 1.45}, 0.075),  // shoulders, near the image edge
  };
  for (const CameraModel* cam : {&plain, &lens}) {
    for (std::size_t k = 0; k < prims.size(); ++k) {
      SCOPED_TRACE(cam->id + " primitive " + std::to_string(k));
      expectRectHoldsEveryHitPixel(*cam, prims[k]);
    }
  }
}

}  // namespace

#pragma once
// The ray-cast primitives of the synthetic classroom: the ellipsoids and capsules the people
// are built of (Primitive), the same prepared for the rays of one camera, which all start at
// its centre (PreparedPrimitive: the per-ray work reduced to a few float products), their ray
// intersection, and the axis-aligned boxes of the room's furniture with their slab test.
// Pure computation: a Primitive is a value, a PreparedPrimitive borrows its Primitive (which
// must outlive it); the functions keep no state and may run on any thread. The intersections
// are inline: the render calls them for every pixel of every primitive's rectangle.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include <opencv2/core.hpp>

namespace roomcast::scene {

// No hit along the ray.
constexpr float kFar = std::numeric_limits<float>::infinity();

// Which of its person's albedos a primitive shows (the head has its own face texture).
enum class Material : std::uint8_t { kHead, kSkin, kShirt, kTrousers, kShoes };

// An ellipsoid (axes columns of `axes`, semi-axes `semi`) or a capsule (segment a-b, radius).
struct Primitive {
  bool capsule = false;
  cv::Vec3d centre, a, b;
  cv::Matx33d axes = cv::Matx33d::eye();
  cv::Vec3d semi{1, 1, 1};
  double radius = 0;
  Material material = Material::kSkin;
  int person = 0;  // index of the person it belongs to (0: the lecturer)
};

// A primitive prepared for one camera: all rays start at the camera centre o.
struct PreparedPrimitive {
  const Primitive* prim = nullptr;
  cv::Rect rect;  // pixels that may see it (clipped to the image)
  // ellipsoid: d' = M d, o' (local unit-sphere coordinates of the camera centre)
  cv::Matx33f m;
  cv::Vec3f o_local;
  float c_term = 0;  // o'.o' - 1
  // capsule
  cv::Vec3f ba, oa;
  float baba = 0, baoa = 0, oaoa_rr = 0, obob_rr = 0;
  // shading: ellipsoid normal = normal * (unit-sphere point); solid colour with camera gain
  cv::Matx33f normal;
  cv::Vec3f colour;
};

// Prepares p for rays from the camera centre o (rect and colour are left to the caller).
PreparedPrimitive prepare(const Primitive& p, const cv::Vec3d& o);

// Distance along the unit ray d to its first hit (t > 0) of a sphere, or kFar: oc is the
// ray's origin relative to the sphere's centre, oc_rr = oc.oc - r^2.
inline float sphereHit(const cv::Vec3f& oc, float oc_rr, const cv::Vec3f& d) {
  const float b = d.dot(oc);
  const float h = b * b - oc_rr;
  if (h < 0) return kFar;
  const float t = -b - std::sqrt(h);
  return t > 0 ? t : kFar;
}

// Distance along the unit ray d (from the camera centre) to the first hit, or kFar.
inline float intersect(const PreparedPrimitive& q, const cv::Vec3f& d) {
  if (!q.prim->capsule) {
    const cv::Vec3f dl = q.m * d;
    const float a = dl.dot(dl), b = q.o_local.dot(dl);
    const float h = b * b - a * q.c_term;
    if (h < 0) return kFar;
    const float t = (-b - std::sqrt(h)) / a;
    return t > 0 ? t : kFar;
  }
  // Inigo Quilez's ray-capsule intersection: the cylinder body, else one of the end caps.
  const float bard = q.ba.dot(d), rdoa = d.dot(q.oa);
  const float a = q.baba - bard * bard;
  const float b = q.baba * rdoa - q.baoa * bard;
  const float c = q.baba * q.oaoa_rr - q.baoa * q.baoa;
  const float h = b * b - a * c;
  if (h < 0) return kFar;
  if (a > 1e-9f) {
    const float t = (-b - std::sqrt(h)) / a;
    const float y = q.baoa + t * bard;
    if (y > 0 && y < q.baba) return t > 0 ? t : kFar;
    if (y <= 0) return sphereHit(q.oa, q.oaoa_rr, d);
    return sphereHit(q.oa - q.ba, q.obob_rr, d);
  }
  return std::min(sphereHit(q.oa, q.oaoa_rr, d), sphereHit(q.oa - q.ba, q.obob_rr, d));
}

// An axis-aligned box of furniture with its albedo (BGR, 0..255).
struct Box {
  cv::Vec3d lo, hi;
  cv::Vec3d albedo;
};

// Slab test of the ray o + t d; returns the entry distance and the face normal. false when
// the ray misses or starts inside the box.
inline bool hitBox(const Box& box, const cv::Vec3d& o, const cv::Vec3d& d, double& t,
                   cv::Vec3d& n) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (o[i] < box.lo[i] || o[i] > box.hi[i]) return false;
      continue;
    }
    double ta = (box.lo[i] - o[i]) / d[i], tb = (box.hi[i] - o[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) {
      t0 = ta;
      axis = i;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (axis < 0) return false;  // camera inside the box
  t = t0;
  n = {0, 0, 0};
  n[axis] = d[axis] > 0 ? -1 : 1;
  return true;
}

}  // namespace roomcast::scene

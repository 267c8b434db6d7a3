#include "roomcast/common/synthetic_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include <nlohmann/json.hpp>

namespace roomcast {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr float kFar = std::numeric_limits<float>::infinity();
constexpr double kFaceVisibleMaxDeg = 75.0;  // beyond this the face is seen from the side
constexpr double kFaceVisibleMinFraction = 0.5;

// --- small helpers -----------------------------------------------------------------------

double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

double wrapPi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

std::uint64_t mix64(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Deterministic hash of integer lattice coordinates to [0, 1).
double hash01(std::uint64_t seed, std::int64_t a, std::int64_t b = 0, std::int64_t c = 0) {
  std::uint64_t h = mix64(seed ^ mix64(static_cast<std::uint64_t>(a) * 0x100000001b3ULL ^
                                       mix64(static_cast<std::uint64_t>(b) + 0x51ed27ULL) ^
                                       mix64(static_cast<std::uint64_t>(c) * 31 + 7)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// Smooth value noise in [0, 1) over the plane.
double valueNoise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double sx = smoothstep(x - fx), sy = smoothstep(y - fy);
  const double a = hash01(seed, ix, iy), b = hash01(seed, ix + 1, iy);
  const double c = hash01(seed, ix, iy + 1), d = hash01(seed, ix + 1, iy + 1);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

double fbm(std::uint64_t seed, double x, double y) {
  return 0.55 * valueNoise(seed, x, y) + 0.3 * valueNoise(seed + 1, 2.1 * x, 2.1 * y) +
         0.15 * valueNoise(seed + 2, 4.3 * x, 4.3 * y);
}

cv::Vec3d lerp(const cv::Vec3d& a, const cv::Vec3d& b, double s) {
  return a + (b - a) * s;
}

// --- the people ----------------------------------------------------------------------------

// Albedos in BGR, 0..255.
struct PersonLook {
  cv::Vec3d skin, hair, shirt, trousers, shoes, lips, iris;
  double height_m;  // head centre height when standing
};

const PersonLook kLecturer{{118, 150, 208}, {28, 40, 62},  {165, 88, 38}, {60, 52, 48},
                           {25, 25, 28},    {70, 70, 160}, {40, 55, 75},  1.63};
const PersonLook kDistractor{{108, 140, 196}, {34, 55, 84},  {150, 98, 52}, {72, 62, 55},
                             {30, 28, 30},    {78, 80, 150}, {45, 60, 70},  1.57};

const cv::Vec3d kHeadSemiAxes{0.078, 0.098, 0.115};  // right, forward, up (m)

// Where a person stands and looks at one moment.
struct PersonPose {
  cv::Vec3d head_centre;
  cv::Vec3d facing, right, up;  // head frame (unit vectors)
  double yaw = 0, pitch = 0;    // radians
  double body_yaw = 0;          // radians
  double walk_phase = 0;        // radians, advances with the distance walked
  double walk_amount = 0;       // 0 standing .. 1 walking
};

// Face features, as (azimuth, elevation) in radians on the unit head sphere. Azimuth is
// positive towards the person's right.
constexpr double kEyeAz = 0.40, kEyeEl = 0.06, kEyeHalfAz = 0.13, kEyeHalfEl = 0.05;
constexpr double kMouthEl = -0.42, kMouthHalfAz = 0.25;

cv::Vec3d headLocalPoint(double az, double el) {
  return {kHeadSemiAxes[0] * std::sin(az) * std::cos(el),
          kHeadSemiAxes[1] * std::cos(az) * std::cos(el), kHeadSemiAxes[2] * std::sin(el)};
}

cv::Vec3d headToWorld(const PersonPose& p, const cv::Vec3d& local) {
  return p.head_centre + p.right * local[0] + p.facing * local[1] + p.up * local[2];
}

// Albedo of the head surface at (azimuth, elevation).
cv::Vec3d headAlbedo(const PersonLook& look, double az, double el) {
  const double aa = std::abs(az);
  // Hair: the back and sides down to the nape, and above a hairline that drops at the temples.
  if (aa > 1.7 && el > -0.75) return look.hair;
  if (aa > 1.2 && el > -0.3 + 0.6 * (1.7 - aa)) return look.hair;
  const double hairline = 0.50 - 0.28 * (aa / 1.2) * (aa / 1.2);
  if (el > hairline) return look.hair;
  if (aa > 1.2) return look.skin * 0.9;  // ears and the nape
  cv::Vec3d c = look.skin;
  const double ea = (aa - kEyeAz) / kEyeHalfAz, ee = (el - kEyeEl) / kEyeHalfEl;
  // Eyebrows: a dark arc above each eye.
  const double brow_el = 0.215 - 0.035 * ea * ea;
  if (std::abs(ea) < 1.35 && std::abs(el - brow_el) < 0.032) return look.hair * 0.8;
  // Eye socket shadow, the eye white, the iris.
  const double socket = ea * ea / 2.6 + (el - kEyeEl + 0.01) * (el - kEyeEl + 0.01) / 0.0121;
  if (socket < 1.0) c *= 0.78 + 0.12 * socket;
  if (ea * ea + ee * ee < 1.0) {
    const double ia = (aa - kEyeAz) / 0.055, ie = (el - kEyeEl) / 0.05;
    if (ia * ia + ie * ie < 1.0) return look.iris * (ia * ia + ie * ie < 0.3 ? 0.4 : 1.0);
    return {200, 205, 215};
  }
  // Nose: shaded flanks, a bright ridge, dark nostrils.
  if (el < 0.0 && el > -0.25) {
    if (aa > 0.07 && aa < 0.13)
      c *= 0.82;
    else if (aa < 0.05)
      c *= 1.08;
  }
  const double na = (aa - 0.06) / 0.035, ne = (el + 0.23) / 0.025;
  if (na * na + ne * ne < 1.0) return look.skin * 0.35;
  // Mouth: lips with a dark line between them.
  if (aa < kMouthHalfAz) {
    const double m = aa / kMouthHalfAz;
    const double half = 0.055 * std::sqrt(1.0 - m * m);
    const double d = el - kMouthEl;
    if (std::abs(d) < 0.012) return look.lips * 0.45;
    if (std::abs(d) < half) return look.lips;
  }
  // Cheeks a little redder.
  const double ca = (aa - 0.55) / 0.2, ce = (el + 0.2) / 0.15;
  if (ca * ca + ce * ce < 1.0) c = lerp(c, cv::Vec3d(c[0] * 0.93, c[1] * 0.93, c[2] * 1.03), 0.7);
  return c;
}

// --- primitives ----------------------------------------------------------------------------

enum class Material : std::uint8_t { kHead, kSkin, kShirt, kTrousers, kShoes };

// An ellipsoid (axes columns of `axes`, semi-axes `semi`) or a capsule (segment a-b, radius).
struct Primitive {
  bool capsule = false;
  cv::Vec3d centre, a, b;
  cv::Matx33d axes = cv::Matx33d::eye();
  cv::Vec3d semi{1, 1, 1};
  double radius = 0;
  Material material = Material::kSkin;
  int person = 0;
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

PreparedPrimitive prepare(const Primitive& p, const cv::Vec3d& o) {
  PreparedPrimitive q;
  q.prim = &p;
  if (!p.capsule) {
    cv::Matx33d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = p.axes(c, r) / p.semi[r];
    q.m = cv::Matx33f(m);
    const cv::Vec3d ol = m * (o - p.centre);
    q.o_local = cv::Vec3f(ol);
    q.c_term = static_cast<float>(ol.dot(ol) - 1.0);
    cv::Matx33d n;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) n(r, c) = p.axes(r, c) / p.semi[c];
    q.normal = cv::Matx33f(n);
  } else {
    const cv::Vec3d ba = p.b - p.a, oa = o - p.a;
    q.ba = cv::Vec3f(ba);
    q.oa = cv::Vec3f(oa);
    q.baba = static_cast<float>(ba.dot(ba));
    q.baoa = static_cast<float>(ba.dot(oa));
    q.oaoa_rr = static_cast<float>(oa.dot(oa) - p.radius * p.radius);
    const cv::Vec3d ob = o - p.b;
    q.obob_rr = static_cast<float>(ob.dot(ob) - p.radius * p.radius);
  }
  return q;
}

float sphereHit(const cv::Vec3f& oc, float oc_rr, const cv::Vec3f& d) {
  const float b = d.dot(oc);
  const float h = b * b - oc_rr;
  if (h < 0) return kFar;
  const float t = -b - std::sqrt(h);
  return t > 0 ? t : kFar;
}

// Distance along the unit ray d (from the camera centre) to the first hit, or kFar.
float intersect(const PreparedPrimitive& q, const cv::Vec3f& d) {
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

// --- the room ------------------------------------------------------------------------------

struct Box {
  cv::Vec3d lo, hi;
  cv::Vec3d albedo;
};

// Slab test; returns the entry distance and the face normal.
bool hitBox(const Box& box, const cv::Vec3d& o, const cv::Vec3d& d, double& t, cv::Vec3d& n) {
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

// Light from above, towards the room (the same for the room and the people).
const cv::Vec3d kLight = cv::normalize(cv::Vec3d(0.25, 0.55, 0.8));
const cv::Vec3f kLightF(kLight);

// The point transform that maps the unit sphere onto an ellipsoid (axes as columns).
cv::Matx44d ellipsoidTransform(const cv::Vec3d& centre, const cv::Matx33d& axes,
                               const cv::Vec3d& semi) {
  cv::Matx44d T = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = axes(r, c) * semi[c];
    T(r, 3) = centre[r];
  }
  return T;
}

// Centre and axis-aligned half extents (ideal pixels) of the silhouette of the ellipsoid
// T(unit sphere): the image of its dual quadric is the dual conic C* = P Q* P^T, whose
// centre is (C*13, C*23) / C*33 and whose tangents x = const solve C*11 - 2x C*13 + x^2 C*33 = 0.
// false when the ellipsoid is not entirely in front of the camera.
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

// Bounding box (distorted pixels) of the ellipsoid's silhouette.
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

cv::Vec3d clampColour(const cv::Vec3d& c) {
  return {std::clamp(c[0], 0.0, 255.0), std::clamp(c[1], 0.0, 255.0), std::clamp(c[2], 0.0, 255.0)};
}

cv::Vec3d mul(const cv::Vec3d& a, const cv::Vec3d& b) {
  return {a[0] * b[0], a[1] * b[1], a[2] * b[2]};
}

// Static geometry: the room's walls, floor, ceiling, board, windows, door, desks and pillar.
class Room {
 public:
  Room(const SceneSection& scene, std::uint64_t seed) : scene_(scene), seed_(seed) {
    size_ = scene.room_size_m;
    const double sx = size_[0] / 8.0;
    board_lo_ = {1.2 * sx, 0.9};
    board_hi_ = {6.8 * sx, 2.1};
    // Two rows of student desks.
    const cv::Vec3d desk{120, 160, 192};
    for (double y : {3.2, 4.5}) {
      if (y + 0.6 > size_[1] - 0.2) continue;
      for (auto [x0, x1] : {std::pair{1.0, 3.3}, std::pair{4.7, 7.0}}) {
        desks_.push_back({{x0 * sx, y, 0.71}, {x1 * sx, y + 0.6, 0.75}, desk});
        desks_.push_back({{x0 * sx, y + 0.55, 0.3}, {x1 * sx, y + 0.58, 0.71}, desk * 0.7});
      }
    }
  }

  // Nearest static surface along the ray: its colour (before camera gain) and distance.
  cv::Vec3d trace(const cv::Vec3d& o, const cv::Vec3d& d, double& t_out) const {
    // Exit point of the room box.
    double t = std::numeric_limits<double>::infinity();
    int axis = 0;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d[i]) < 1e-12) continue;
      const double ti = ((d[i] > 0 ? size_[i] : 0.0) - o[i]) / d[i];
      if (ti < t) {
        t = ti;
        axis = i;
      }
    }
    cv::Vec3d n{0, 0, 0};
    n[axis] = d[axis] > 0 ? -1 : 1;
    int hit = 0;  // 0 room, 1 pillar, 2 desk
    const Box* desk_hit = nullptr;
    if (scene_.occluder) {
      const double px = scene_.pillar_xy_m[0], py = scene_.pillar_xy_m[1],
                   r = scene_.pillar_radius_m;
      const double ox = o[0] - px, oy = o[1] - py;
      const double a = d[0] * d[0] + d[1] * d[1], b = ox * d[0] + oy * d[1];
      const double c = ox * ox + oy * oy - r * r;
      const double h = b * b - a * c;
      if (a > 1e-12 && h >= 0) {
        const double tp = (-b - std::sqrt(h)) / a;
        if (tp > 0 && tp < t) {
          t = tp;
          hit = 1;
          const cv::Vec3d q = o + d * tp;
          n = cv::normalize(cv::Vec3d(q[0] - px, q[1] - py, 0));
        }
      }
    }
    for (const Box& box : desks_) {
      double tb;
      cv::Vec3d nb;
      if (hitBox(box, o, d, tb, nb) && tb < t) {
        t = tb;
        n = nb;
        hit = 2;
        desk_hit = &box;
      }
    }
    t_out = t;
    const cv::Vec3d q = o + d * t;
    cv::Vec3d albedo;
    if (hit == 1) {
      const double ang = std::atan2(q[1] - scene_.pillar_xy_m[1], q[0] - scene_.pillar_xy_m[0]);
      albedo = cv::Vec3d(150, 152, 155) * (0.88 + 0.2 * fbm(seed_ + 40, ang * 3.0, q[2] * 6.0));
    } else if (hit == 2) {
      albedo = desk_hit->albedo * (0.92 + 0.12 * valueNoise(seed_ + 50, q[0] * 20, q[1] * 2));
    } else {
      albedo = roomAlbedo(q, axis, d[axis] > 0);
    }
    double shade = 0.62 + 0.38 * std::max(0.0, n.dot(kLight));
    // A little ambient occlusion towards the room's edges.
    if (hit == 0) {
      double edge = 1e9;
      for (int i = 0; i < 3; ++i)
        if (i != axis) edge = std::min({edge, q[i], size_[i] - q[i]});
      shade *= 1.0 - 0.18 * std::exp(-edge / 0.25);
    }
    return albedo * shade;
  }

 private:
  cv::Vec3d roomAlbedo(const cv::Vec3d& q, int axis, bool positive) const {
    const double x = q[0], y = q[1], z = q[2];
    if (axis == 2 && !positive) {  // floor: wooden planks along x
      const double plank_w = 0.14;
      const auto j = static_cast<std::int64_t>(std::floor(y / plank_w));
      const double off = hash01(seed_ + 10, j) * 1.3;
      const auto k = static_cast<std::int64_t>(std::floor((x + off) / 1.3));
      const double tone = 0.8 + 0.35 * hash01(seed_ + 11, j, k);
      const double grain = 0.88 + 0.16 * valueNoise(seed_ + 12, x * 6.0, y * 60.0);
      const double fy = y / plank_w - std::floor(y / plank_w);
      const double fx = (x + off) / 1.3 - std::floor((x + off) / 1.3);
      const double gap = (fy < 0.05 || fx < 0.006) ? 0.55 : 1.0;
      return cv::Vec3d(58, 92, 138) * (tone * grain * gap);
    }
    if (axis == 2) {  // ceiling tiles
      const double fx = x / 0.6 - std::floor(x / 0.6), fy = y / 0.6 - std::floor(y / 0.6);
      const bool line = fx < 0.03 || fy < 0.03;
      return cv::Vec3d(222, 226, 228) *
             (line ? 0.8 : 0.97 + 0.03 * valueNoise(seed_ + 13, x * 9, y * 9));
    }
    // Walls: a plaster texture, a skirting board.
    const double u = axis == 0 ? y : x;  // horizontal coordinate along the wall
    if (z < 0.1) return {62, 64, 70};
    cv::Vec3d wall = cv::Vec3d(172, 196, 214) *
                     (0.9 + 0.14 * fbm(seed_ + 20 + axis * 2 + positive, u * 3.0, z * 3.0));
    if (axis == 1 && !positive) return frontWall(x, z, wall);
    if (axis == 0 && positive) {  // right wall: two windows
      for (double y0 : {1.2, 3.2}) {
        if (y > y0 && y < y0 + 1.4 && z > 1.0 && z < 2.4) {
          const double fy = y - y0, fz = z - 1.0;
          const bool frame =
              fy < 0.05 || fy > 1.35 || fz < 0.05 || fz > 1.35 || std::abs(fy - 0.7) < 0.025;
          if (frame) return {225, 228, 230};
          return cv::Vec3d(245, 222, 190) * (0.9 + 0.1 * fz / 1.4) +
                 cv::Vec3d(10, 10, 10) * valueNoise(seed_ + 30, y * 2, z * 2);
        }
      }
    }
    if (axis == 0 && !positive) {  // left wall: a notice board with papers
      if (y > 3.8 && y < 5.2 && z > 1.1 && z < 1.8) {
        for (int i = 0; i < 6; ++i) {
          const double py = 3.9 + 1.15 * hash01(seed_ + 31, i),
                       pz = 1.15 + 0.4 * hash01(seed_ + 32, i);
          if (y > py && y < py + 0.2 && z > pz && z < pz + 0.26)
            return cv::Vec3d(235, 238, 240) - cv::Vec3d(30, 10, 0) * hash01(seed_ + 33, i);
        }
        return cv::Vec3d(70, 120, 165) * (0.85 + 0.25 * valueNoise(seed_ + 34, y * 40, z * 40));
      }
    }
    if (axis == 1 && positive) {  // back wall: a door
      if (x > 0.6 && x < 1.5 && z < 2.1) {
        if (std::abs(x - 1.38) < 0.03 && std::abs(z - 1.0) < 0.02) return {160, 165, 170};
        return cv::Vec3d(48, 78, 118) * (0.9 + 0.15 * valueNoise(seed_ + 35, x * 3, z * 30));
      }
    }
    return wall;
  }

  // The blackboard: a green board in an aluminium frame with lines of chalk writing.
  cv::Vec3d frontWall(double x, double z, const cv::Vec3d& wall) const {
    const double frame = 0.035;
    if (x < board_lo_[0] - frame || x > board_hi_[0] + frame || z < board_lo_[1] - frame ||
        z > board_hi_[1] + frame)
      return wall;
    if (x < board_lo_[0] || x > board_hi_[0] || z < board_lo_[1] || z > board_hi_[1])
      return {178, 180, 184};
    cv::Vec3d board = cv::Vec3d(52, 78, 44) * (0.9 + 0.2 * fbm(seed_ + 40, x * 2.5, z * 2.5));
    // Chalk writing: rows of words, each a run of glyph cells with a random 3x5 bitmap.
    const double row_h = 0.13, glyph_w = 0.045, glyph_h = 0.075;
    const double rz = (board_hi_[1] - 0.08 - z) / row_h;
    const auto row = static_cast<std::int64_t>(std::floor(rz));
    const double in_row = (rz - std::floor(rz)) * row_h;
    if (row >= 0 && row < 7 && in_row < glyph_h) {
      const double line_len =
          (0.35 + 0.6 * hash01(seed_ + 41, row)) * (board_hi_[0] - board_lo_[0] - 0.3);
      const double gx = (x - board_lo_[0] - 0.15) / glyph_w;
      if (gx > 0 && gx * glyph_w < line_len) {
        const auto cell = static_cast<std::int64_t>(std::floor(gx));
        const bool space = hash01(seed_ + 42, row, cell) < 0.16;
        if (!space) {
          const double cx = (gx - std::floor(gx)) * 4.0;  // 3 columns + 1 spacing
          const double cy = in_row / glyph_h * 5.0;
          if (cx < 3.0) {
            const auto bits = static_cast<std::uint32_t>(hash01(seed_ + 43, row, cell) * 32768.0);
            const int bit = static_cast<int>(cy) * 3 + static_cast<int>(cx);
            if ((bits >> bit) & 1u) return {200, 212, 210};
          }
        }
      }
    }
    return board;
  }

  SceneSection scene_;
  std::uint64_t seed_;
  cv::Vec3d size_;
  cv::Vec2d board_lo_, board_hi_;
  std::vector<Box> desks_;
};

// --- motion --------------------------------------------------------------------------------

// The path is authored for a 20 s loop in the default 8 x 6 m room and stretched to the
// configured duration and room width.
constexpr double kPathPeriod = 20.0;

struct PathKey {
  double t, x, y;
};
constexpr std::array<PathKey, 6> kPath{{{0, 2.0, 1.5},
                                        {6, 3.6, 1.4},
                                        {9, 3.6, 1.4},
                                        {13.5, 5.5, 1.5},
                                        {17, 5.5, 1.5},
                                        {20, 2.0, 1.5}}};

// Head orientation holds: look at camera `target` (an index into the camera list, modulo
// its size), or at the board (-1), from `begin` to `end`; turn smoothly in between.
struct Hold {
  double begin, end;
  int target;
};
constexpr std::array<Hold, 5> kHolds{
    {{-0.5, 5.5, 0}, {6.5, 10.5, 1}, {11.5, 13.0, -1}, {14.0, 18.5, 2}, {19.5, 25.5, 0}}};

struct Motion {
  double x, y;
  double distance;  // walked since the loop started (m)
  double speed;     // m/s in path time
  double heading;   // radians
};

Motion pathAt(double tau, double x_scale) {
  tau = std::fmod(tau, kPathPeriod);
  if (tau < 0) tau += kPathPeriod;
  double walked = 0;
  for (std::size_t i = 0; i + 1 < kPath.size(); ++i) {
    const PathKey& a = kPath[i];
    const PathKey& b = kPath[i + 1];
    const double dx = (b.x - a.x) * x_scale, dy = b.y - a.y;
    const double len = std::hypot(dx, dy);
    if (tau <= b.t || i + 2 == kPath.size()) {
      const double s = std::clamp((tau - a.t) / (b.t - a.t), 0.0, 1.0);
      const double e = smoothstep(s);
      const double de = 6.0 * s * (1.0 - s) / (b.t - a.t);
      Motion m;
      m.x = a.x * x_scale + dx * e;
      m.y = a.y + dy * e;
      m.distance = walked + len * e;
      m.speed = len * de;
      m.heading = len > 1e-9 ? std::atan2(dy, dx) : 0.0;
      return m;
    }
    walked += len;
  }
  return {};
}

cv::Vec3d facingVector(double yaw, double pitch) {
  return {std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch)};
}

void setHeadFrame(PersonPose& p) {
  p.facing = facingVector(p.yaw, p.pitch);
  p.right = cv::normalize(p.facing.cross(cv::Vec3d(0, 0, 1)));
  p.up = p.right.cross(p.facing);
}

}  // namespace

// --- the scene -----------------------------------------------------------------------------

struct SyntheticScene::Impl {
  RoomConfig room;
  std::uint64_t seed;
  std::vector<CameraModel> cameras;
  std::vector<cv::Vec3d> centres;
  std::vector<cv::Vec3d> gains;
  Room statics;
  std::vector<cv::Mat3b> backgrounds;        // with the camera's colour gain
  std::vector<cv::Mat1f> depths;             // distance to the nearest static surface (m)
  std::vector<std::vector<cv::Vec3f>> rays;  // unit world ray per pixel
  // Gaussian sensor noise, twice a frame's bytes, split into its positive and negative parts.
  std::vector<std::uint8_t> noise_up, noise_down;
  double distractor_phase = 0;

  Impl(const RoomConfig& r, std::uint64_t s) : room(r), seed(s), statics(r.scene, mix64(s + 1)) {
    for (const auto& c : room.cameras) {
      cameras.push_back(cameraModel(room, c));
      centres.push_back(cameras.back().centre());
      gains.push_back(c.color_gain);
    }
    distractor_phase = 2 * kPi * hash01(seed, 77);
    for (std::size_t i = 0; i < cameras.size(); ++i) buildBackground(i);
    std::size_t max_bytes = 0;
    for (const auto& cam : cameras)
      max_bytes = std::max(max_bytes, static_cast<std::size_t>(cam.image_size.area()) * 3);
    noise_up.resize(2 * max_bytes);
    noise_down.resize(2 * max_bytes);
    std::mt19937_64 rng(mix64(seed ^ 0x6e6f697365ULL));
    const double sigma = room.scene.noise_sigma;
    auto store = [&](std::size_t i, double value) {
      const long n = std::clamp(std::lround(value), -255L, 255L);
      noise_up[i] = static_cast<std::uint8_t>(std::max(0L, n));
      noise_down[i] = static_cast<std::uint8_t>(std::max(0L, -n));
    };
    for (std::size_t i = 0; i < noise_up.size(); i += 2) {
      // Box-Muller from the raw 64-bit stream (bit-exact everywhere, unlike
      // std::normal_distribution).
      const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * (1.0 / 9007199254740993.0);
      const double u2 = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
      const double r = sigma * std::sqrt(-2.0 * std::log(u1));
      store(i, r * std::cos(2 * kPi * u2));
      if (i + 1 < noise_up.size()) store(i + 1, r * std::sin(2 * kPi * u2));
    }
  }

  void buildBackground(std::size_t ci) {
    const CameraModel& cam = cameras[ci];
    const int w = cam.image_size.width, h = cam.image_size.height;
    cv::Mat3b bg(h, w);
    cv::Mat1f depth(h, w);
    std::vector<cv::Vec3f> ray(static_cast<std::size_t>(w) * h);
    const cv::Vec3d o = centres[ci];
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const cv::Vec3d d = cam.rayDirection({static_cast<double>(u), static_cast<double>(v)});
        ray[static_cast<std::size_t>(v) * w + u] = cv::Vec3f(d);
        double t;
        const cv::Vec3d c = clampColour(mul(statics.trace(o, d, t), gains[ci]));
        bg(v, u) =
            cv::Vec3b(static_cast<uchar>(std::lround(c[0])), static_cast<uchar>(std::lround(c[1])),
                      static_cast<uchar>(std::lround(c[2])));
        depth(v, u) = static_cast<float>(t);
      }
    }
    backgrounds.push_back(bg);
    depths.push_back(depth);
    rays.push_back(std::move(ray));
  }

  double pathTime(std::int64_t frame) const {
    const std::int64_t n = frameCount();
    const std::int64_t f = ((frame % n) + n) % n;
    return kPathPeriod * static_cast<double>(f) / static_cast<double>(n);
  }

  std::int64_t frameCount() const {
    return std::max<std::int64_t>(1, std::llround(room.scene.duration_s * room.scene.fps));
  }

  double xScale() const { return room.scene.room_size_m[0] / 8.0; }

  // Yaw and pitch (radians) that look from `head` at hold target `target`.
  std::pair<double, double> lookAt(const cv::Vec3d& head, int target) const {
    if (target < 0 || cameras.empty()) return {-kPi / 2, 6 * kDeg};
    const cv::Vec3d d = centres[static_cast<std::size_t>(target) % centres.size()] - head;
    return {std::atan2(d[1], d[0]), std::atan2(d[2], std::hypot(d[0], d[1]))};
  }

  cv::Vec3d lecturerHead(double tau) const {
    const Motion m = pathAt(tau, xScale());
    const double walk = std::clamp(m.speed / 0.4, 0.0, 1.0);
    const double bob = 0.012 * walk * std::abs(std::sin(2 * kPi * m.distance / 1.3));
    return {m.x, m.y, kLecturer.height_m + bob};
  }

  PersonPose lecturer(double tau) const {
    PersonPose p;
    const Motion m = pathAt(tau, xScale());
    p.walk_amount = std::clamp(m.speed / 0.4, 0.0, 1.0);
    p.walk_phase = 2 * kPi * m.distance / 1.3;
    p.head_centre = lecturerHead(tau);
    // Head orientation from the holds.
    double yaw = 0, pitch = 0;
    bool set = false;
    for (std::size_t i = 0; i < kHolds.size() && !set; ++i) {
      const Hold& h = kHolds[i];
      if (tau >= h.begin && tau <= h.end) {
        std::tie(yaw, pitch) = lookAt(p.head_centre, h.target);
        set = true;
      } else if (i + 1 < kHolds.size() && tau > h.end && tau < kHolds[i + 1].begin) {
        const Hold& n = kHolds[i + 1];
        const auto [y0, p0] = lookAt(lecturerHead(h.end), h.target);
        const auto [y1, p1] = lookAt(lecturerHead(n.begin), n.target);
        const double s = smoothstep((tau - h.end) / (n.begin - h.end));
        yaw = y0 + wrapPi(y1 - y0) * s;
        pitch = p0 + (p1 - p0) * s;
        set = true;
      }
    }
    // Small natural head movements (periods divide the loop, so it stays seamless).
    yaw += 4 * kDeg * std::sin(2 * kPi * tau / 4.0);
    pitch += 3 * kDeg * std::sin(2 * kPi * tau / 2.5);
    p.yaw = wrapPi(yaw);
    p.pitch = pitch;
    setHeadFrame(p);
    // The body follows the head, turned part of the way towards where it walks.
    const double twist = std::clamp(wrapPi(m.heading - p.yaw), -kPi / 2, kPi / 2);
    p.body_yaw = p.yaw + 0.5 * twist * p.walk_amount;
    return p;
  }

  PersonPose distractor(double tau) const {
    PersonPose p;
    const double ph = distractor_phase;
    const double x = 6.6 * xScale() + 0.12 * std::sin(2 * kPi * tau / 10.0 + ph);
    const double y = 0.9 + 0.05 * std::sin(2 * kPi * tau / 5.0 + ph);
    p.head_centre = {x, y, kDistractor.height_m};
    p.yaw = (110 + 35 * std::sin(2 * kPi * tau / (20.0 / 3.0) + ph)) * kDeg;
    p.pitch = 4 * kDeg * std::sin(2 * kPi * tau / 4.0 + ph);
    setHeadFrame(p);
    p.body_yaw = 100 * kDeg;
    return p;
  }

  std::vector<Primitive> people(double tau, PersonPose& lect) const {
    std::vector<Primitive> prims;
    prims.reserve(32);
    lect = lecturer(tau);
    addPerson(prims, lect, kLecturer, 0);
    if (room.scene.distractor) addPerson(prims, distractor(tau), kDistractor, 1);
    return prims;
  }

  static void addPerson(std::vector<Primitive>& out, const PersonPose& p, const PersonLook& look,
                        int person) {
    const cv::Vec3d z{0, 0, 1};
    const cv::Vec3d bf{std::cos(p.body_yaw), std::sin(p.body_yaw), 0};
    const cv::Vec3d br{std::sin(p.body_yaw), -std::cos(p.body_yaw), 0};
    const cv::Vec3d base{p.head_centre[0], p.head_centre[1], 0};
    const double s = look.height_m / 1.63;
    auto ellipsoid = [&](const cv::Vec3d& c, const cv::Vec3d& r, const cv::Vec3d& f,
                         const cv::Vec3d& u, const cv::Vec3d& semi, Material m) {
      Primitive q;
      q.centre = c;
      for (int i = 0; i < 3; ++i) {
        q.axes(i, 0) = r[i];
        q.axes(i, 1) = f[i];
        q.axes(i, 2) = u[i];
      }
      q.semi = semi;
      q.material = m;
      q.person = person;
      out.push_back(q);
    };
    auto capsule = [&](const cv::Vec3d& a, const cv::Vec3d& b, double radius, Material m) {
      Primitive q;
      q.capsule = true;
      q.a = a;
      q.b = b;
      q.centre = 0.5 * (a + b);
      q.radius = radius;
      q.material = m;
      q.person = person;
      out.push_back(q);
    };
    // The head comes first: truth() relies on it.
    ellipsoid(p.head_centre, p.right, p.facing, p.up, kHeadSemiAxes, Material::kHead);
    capsule(base + z * (1.42 * s), p.head_centre - p.up * 0.07, 0.052, Material::kSkin);
    ellipsoid(base + z * (1.19 * s), br, bf, z, {0.185, 0.115, 0.32 * s}, Material::kShirt);
    capsule(base + z * (1.40 * s) - br * 0.15, base + z * (1.40 * s) + br * 0.15, 0.075,
            Material::kShirt);
    ellipsoid(base + z * (0.90 * s), br, bf, z, {0.17, 0.11, 0.12}, Material::kTrousers);
    const double swing = std::sin(p.walk_phase) * p.walk_amount;
    for (int side : {-1, 1}) {
      const cv::Vec3d shoulder = base + z * (1.39 * s) + br * (0.2 * side);
      const cv::Vec3d hand =
          base + z * (0.86 * s) + br * (0.23 * side) + bf * (-0.12 * side * swing);
      capsule(shoulder, hand, 0.05, Material::kShirt);
      ellipsoid(hand - z * 0.03, br, bf, z, {0.045, 0.045, 0.05}, Material::kSkin);
      const cv::Vec3d hip = base + z * (0.88 * s) + br * (0.09 * side);
      const cv::Vec3d ankle = base + z * 0.1 + br * (0.1 * side) + bf * (0.2 * side * swing);
      capsule(hip, ankle, 0.068, Material::kTrousers);
      capsule(ankle - bf * 0.03 - z * 0.05, ankle + bf * 0.12 - z * 0.05, 0.05, Material::kShoes);
    }
  }

  // Pixel rectangle (clipped to the image) that contains the primitive's projection: the
  // exact bounding box of the silhouette conic of the ellipsoid, or of the two end spheres
  // of a capsule (whose hull contains the capsule's projection).
  cv::Rect primitiveRect(const Primitive& p, std::size_t ci) const {
    const CameraModel& cam = cameras[ci];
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

  struct Prepared {
    std::vector<PreparedPrimitive> prims;
    cv::Rect all;  // union of the primitives' rectangles
  };

  Prepared prepareFor(const std::vector<Primitive>& prims, std::size_t ci) const {
    Prepared out;
    out.prims.reserve(prims.size());
    for (const auto& p : prims) {
      PreparedPrimitive q = prepare(p, centres[ci]);
      q.rect = primitiveRect(p, ci);
      const PersonLook& look = p.person == 0 ? kLecturer : kDistractor;
      cv::Vec3d albedo = look.skin;
      switch (p.material) {
        case Material::kHead:
        case Material::kSkin:
          break;
        case Material::kShirt:
          albedo = look.shirt;
          break;
        case Material::kTrousers:
          albedo = look.trousers;
          break;
        case Material::kShoes:
          albedo = look.shoes;
          break;
      }
      q.colour = cv::Vec3f(mul(albedo, gains[ci]));
      out.all |= q.rect;
      out.prims.push_back(q);
    }
    return out;
  }

  // Colour (with the camera's gain) of primitive q where the ray d hits it at distance t.
  cv::Vec3f shade(const PreparedPrimitive& q, const cv::Vec3f& d, float t, std::size_t ci) const {
    const Primitive& p = *q.prim;
    cv::Vec3f n;
    cv::Vec3f colour = q.colour;
    if (!p.capsule) {
      const cv::Vec3f local = q.o_local + (q.m * d) * t;  // on the unit sphere
      n = q.normal * local;
      if (p.material == Material::kHead) {
        const double az = std::atan2(local[0], local[1]);
        const double el = std::asin(std::clamp(static_cast<double>(local[2]), -1.0, 1.0));
        colour =
            cv::Vec3f(mul(headAlbedo(p.person == 0 ? kLecturer : kDistractor, az, el), gains[ci]));
      }
    } else {
      const cv::Vec3f qa = q.oa + d * t;  // hit point relative to the segment start
      const float h = std::clamp(qa.dot(q.ba) / q.baba, 0.0f, 1.0f);
      n = qa - q.ba * h;
    }
    n *= 1.0f / std::sqrt(n.dot(n));
    const float s =
        0.36f + 0.45f * std::max(0.0f, n.dot(kLightF)) + 0.3f * std::max(0.0f, -n.dot(d));
    return colour * s;
  }

  // Scratch buffers of the thread that renders (render() may run on several threads at once).
  struct Scratch {
    std::vector<float> depth;
    std::vector<std::uint8_t> index;
  };

  void render(std::int64_t frame, int ci_int, cv::Mat& out) const {
    const auto ci = static_cast<std::size_t>(ci_int);
    const cv::Mat3b& bg = backgrounds.at(ci);
    bg.copyTo(out);
    PersonPose lect;
    const std::vector<Primitive> prims = people(pathTime(frame), lect);
    const Prepared prep = prepareFor(prims, ci);
    const cv::Rect all = prep.all;
    if (!all.empty()) {
      // Pass 1: ray-cast every primitive over its rectangle into a local depth buffer that
      // starts at the static background's depth. Pass 2: shade the winners.
      thread_local Scratch scratch;
      const std::size_t area = static_cast<std::size_t>(all.area());
      if (scratch.depth.size() < area) {
        scratch.depth.resize(area);
        scratch.index.resize(area);
      }
      float* zb = scratch.depth.data();
      std::uint8_t* ib = scratch.index.data();
      const cv::Mat1f& depth = depths[ci];
      for (int v = 0; v < all.height; ++v) {
        std::copy_n(depth.ptr<float>(all.y + v) + all.x, all.width,
                    zb + static_cast<std::size_t>(v) * all.width);
        std::fill_n(ib + static_cast<std::size_t>(v) * all.width, all.width, std::uint8_t{255});
      }
      const std::vector<cv::Vec3f>& ray = rays[ci];
      const int w = bg.cols;
      for (std::size_t k = 0; k < prep.prims.size() && k < 255; ++k) {
        const PreparedPrimitive& q = prep.prims[k];
        for (int v = q.rect.y; v < q.rect.y + q.rect.height; ++v) {
          const cv::Vec3f* rrow = ray.data() + static_cast<std::size_t>(v) * w;
          float* zrow = zb + static_cast<std::size_t>(v - all.y) * all.width - all.x;
          std::uint8_t* irow = ib + static_cast<std::size_t>(v - all.y) * all.width - all.x;
          for (int u = q.rect.x; u < q.rect.x + q.rect.width; ++u) {
            const float t = intersect(q, rrow[u]);
            if (t < zrow[u]) {
              zrow[u] = t;
              irow[u] = static_cast<std::uint8_t>(k);
            }
          }
        }
      }
      for (int v = all.y; v < all.y + all.height; ++v) {
        const cv::Vec3f* rrow = ray.data() + static_cast<std::size_t>(v) * w;
        const float* zrow = zb + static_cast<std::size_t>(v - all.y) * all.width - all.x;
        const std::uint8_t* irow = ib + static_cast<std::size_t>(v - all.y) * all.width - all.x;
        auto* orow = out.ptr<cv::Vec3b>(v);
        for (int u = all.x; u < all.x + all.width; ++u) {
          if (irow[u] == 255) continue;
          const cv::Vec3f c = shade(prep.prims[irow[u]], rrow[u], zrow[u], ci);
          orow[u] = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                              cv::saturate_cast<uchar>(c[2]));
        }
      }
    }
    addNoise(frame, ci_int, out);
  }

  void addNoise(std::int64_t frame, int ci, cv::Mat& out) const {
    if (room.scene.noise_sigma <= 0) return;
    const std::size_t bytes = out.total() * 3;
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      static_cast<std::uint32_t>(frame), static_cast<std::uint32_t>(frame >> 32),
                      static_cast<std::uint32_t>(ci)};
    std::mt19937_64 rng(seq);
    // A random window into the pool: saturating add of the positive part, subtract of the
    // negative part (OpenCV's SIMD kernels).
    const std::size_t offset = static_cast<std::size_t>(rng() % (noise_up.size() - bytes + 1));
    const cv::Mat up(out.rows, out.cols, CV_8UC3,
                     const_cast<std::uint8_t*>(noise_up.data() + offset));
    const cv::Mat down(out.rows, out.cols, CV_8UC3,
                       const_cast<std::uint8_t*>(noise_down.data() + offset));
    cv::add(out, up, out);
    cv::subtract(out, down, out);
  }

  // The projected head ellipse (centre, axis-aligned half extents) from the silhouette conic.
  bool headEllipse(const PersonPose& p, std::size_t ci, CameraTruth& ct) const {
    const CameraModel& cam = cameras[ci];
    cv::Matx33d axes;
    for (int r = 0; r < 3; ++r) {
      axes(r, 0) = p.right[r];
      axes(r, 1) = p.facing[r];
      axes(r, 2) = p.up[r];
    }
    cv::Point2d centre, half;
    if (!conicEllipse(cam, ellipsoidTransform(p.head_centre, axes, kHeadSemiAxes), centre, half))
      return false;
    centre = cam.distortPixel(centre);
    ct.x_px = centre.x;
    ct.y_px = centre.y;
    ct.hx_px = half.x;
    ct.hy_px = half.y;
    return true;
  }

  // Fraction of the head's silhouette pixels that are inside the image and not hidden.
  double visibleFraction(const CameraTruth& ct, const Prepared& prep, std::size_t ci) const {
    const CameraModel& cam = cameras[ci];
    const int w = cam.image_size.width, h = cam.image_size.height;
    const int u0 = static_cast<int>(std::floor(ct.x_px - ct.hx_px)) - 1,
              u1 = static_cast<int>(std::ceil(ct.x_px + ct.hx_px)) + 1;
    const int v0 = static_cast<int>(std::floor(ct.y_px - ct.hy_px)) - 1,
              v1 = static_cast<int>(std::ceil(ct.y_px + ct.hy_px)) + 1;
    const double area = static_cast<double>(u1 - u0 + 1) * (v1 - v0 + 1);
    const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(area / 6000.0))));
    PreparedPrimitive head = prep.prims.front();
    std::int64_t total = 0, visible = 0;
    for (int v = v0; v <= v1; v += step) {
      for (int u = u0; u <= u1; u += step) {
        const bool inside = u >= 0 && v >= 0 && u < w && v < h;
        const cv::Vec3f d =
            inside ? rays[ci][static_cast<std::size_t>(v) * w + u]
                   : cv::Vec3f(cam.rayDirection({static_cast<double>(u), static_cast<double>(v)}));
        const float th = intersect(head, d);
        if (th == kFar) continue;
        ++total;
        if (!inside || th >= depths[ci](v, u)) continue;
        bool hidden = false;
        const cv::Point px(u, v);
        // Only other people hide the head: the lecturer's own neck in front of the chin
        // is part of what a camera sees of the head.
        for (std::size_t k = 1; k < prep.prims.size() && !hidden; ++k)
          hidden = prep.prims[k].prim->person != 0 && prep.prims[k].rect.contains(px) &&
                   intersect(prep.prims[k], d) < th;
        if (!hidden) ++visible;
      }
    }
    return total > 0 ? static_cast<double>(visible) / static_cast<double>(total) : 0.0;
  }

  SceneTruth truth(std::int64_t frame) const {
    SceneTruth st;
    st.frame = frame;
    st.time_s = static_cast<double>(frame) / room.scene.fps;
    PersonPose p;
    const std::vector<Primitive> prims = people(pathTime(frame), p);
    st.head_centre_m = p.head_centre;
    st.facing = p.facing;
    st.head_yaw_deg = p.yaw / kDeg;
    st.head_pitch_deg = p.pitch / kDeg;
    // The person's left eye (outer, inner corner), right eye (inner, outer), mouth left, right.
    st.face_points_m = {headToWorld(p, headLocalPoint(-(kEyeAz + kEyeHalfAz), kEyeEl)),
                        headToWorld(p, headLocalPoint(-(kEyeAz - kEyeHalfAz), kEyeEl)),
                        headToWorld(p, headLocalPoint(kEyeAz - kEyeHalfAz, kEyeEl)),
                        headToWorld(p, headLocalPoint(kEyeAz + kEyeHalfAz, kEyeEl)),
                        headToWorld(p, headLocalPoint(-kMouthHalfAz, kMouthEl)),
                        headToWorld(p, headLocalPoint(kMouthHalfAz, kMouthEl))};
    double best_angle = 1e9;
    for (std::size_t ci = 0; ci < cameras.size(); ++ci) {
      CameraTruth ct;
      ct.camera_id = cameras[ci].id;
      const cv::Vec3d to_cam = cv::normalize(centres[ci] - p.head_centre);
      ct.face_angle_deg = std::acos(std::clamp(to_cam.dot(p.facing), -1.0, 1.0)) / kDeg;
      if (headEllipse(p, ci, ct))
        ct.visible_fraction = visibleFraction(ct, prepareFor(prims, ci), ci);
      ct.face_visible =
          ct.face_angle_deg < kFaceVisibleMaxDeg && ct.visible_fraction >= kFaceVisibleMinFraction;
      for (const auto& fp : st.face_points_m) {
        const auto px = cameras[ci].project(fp);
        ct.face_points_px.push_back(px ? *px : cv::Point2d(std::nan(""), std::nan("")));
      }
      if (ct.face_visible && ct.face_angle_deg < best_angle) {
        best_angle = ct.face_angle_deg;
        st.most_frontal_camera = ct.camera_id;
      }
      st.cameras.push_back(std::move(ct));
    }
    return st;
  }
};

SyntheticScene::SyntheticScene(const RoomConfig& room, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(room, seed)) {}

SyntheticScene::~SyntheticScene() = default;

const std::vector<CameraModel>& SyntheticScene::cameras() const {
  return impl_->cameras;
}

int SyntheticScene::cameraIndex(const std::string& id) const {
  for (std::size_t i = 0; i < impl_->cameras.size(); ++i)
    if (impl_->cameras[i].id == id) return static_cast<int>(i);
  return -1;
}

double SyntheticScene::fps() const {
  return impl_->room.scene.fps;
}

std::int64_t SyntheticScene::frameCount() const {
  return impl_->frameCount();
}

void SyntheticScene::render(std::int64_t frame, int camera_index, cv::Mat& out) const {
  impl_->render(frame, camera_index, out);
}

SceneTruth SyntheticScene::truth(std::int64_t frame) const {
  return impl_->truth(frame);
}

namespace {

nlohmann::json vec(const cv::Vec3d& v) {
  return {v[0], v[1], v[2]};
}

cv::Vec3d vecFrom(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

double num(const nlohmann::json& j) {
  return j.is_null() ? std::nan("") : j.get<double>();
}

}  // namespace

std::string truthToJson(const SceneTruth& t) {
  nlohmann::json j;
  j["frame"] = t.frame;
  j["time_s"] = t.time_s;
  j["head_centre_m"] = vec(t.head_centre_m);
  j["facing"] = vec(t.facing);
  j["head_yaw_deg"] = t.head_yaw_deg;
  j["head_pitch_deg"] = t.head_pitch_deg;
  j["face_points_m"] = nlohmann::json::array();
  for (const auto& p : t.face_points_m) j["face_points_m"].push_back(vec(p));
  j["most_frontal_camera"] = t.most_frontal_camera;
  j["cameras"] = nlohmann::json::array();
  for (const auto& c : t.cameras) {
    nlohmann::json jc;
    jc["id"] = c.camera_id;
    jc["x_px"] = c.x_px;
    jc["y_px"] = c.y_px;
    jc["hx_px"] = c.hx_px;
    jc["hy_px"] = c.hy_px;
    jc["visible_fraction"] = c.visible_fraction;
    jc["face_visible"] = c.face_visible;
    jc["face_angle_deg"] = c.face_angle_deg;
    jc["face_points_px"] = nlohmann::json::array();
    for (const auto& p : c.face_points_px) {
      if (std::isfinite(p.x) && std::isfinite(p.y))
        jc["face_points_px"].push_back({p.x, p.y});
      else
        jc["face_points_px"].push_back({nullptr, nullptr});
    }
    j["cameras"].push_back(jc);
  }
  return j.dump();
}

SceneTruth truthFromJson(const std::string& line) {
  const nlohmann::json j = nlohmann::json::parse(line);
  SceneTruth t;
  t.frame = j.at("frame").get<std::int64_t>();
  t.time_s = j.at("time_s").get<double>();
  t.head_centre_m = vecFrom(j.at("head_centre_m"));
  t.facing = vecFrom(j.at("facing"));
  t.head_yaw_deg = j.at("head_yaw_deg").get<double>();
  t.head_pitch_deg = j.at("head_pitch_deg").get<double>();
  for (const auto& p : j.at("face_points_m")) t.face_points_m.push_back(vecFrom(p));
  t.most_frontal_camera = j.at("most_frontal_camera").get<std::string>();
  for (const auto& jc : j.at("cameras")) {
    CameraTruth c;
    c.camera_id = jc.at("id").get<std::string>();
    c.x_px = jc.at("x_px").get<double>();
    c.y_px = jc.at("y_px").get<double>();
    c.hx_px = jc.at("hx_px").get<double>();
    c.hy_px = jc.at("hy_px").get<double>();
    c.visible_fraction = jc.at("visible_fraction").get<double>();
    c.face_visible = jc.at("face_visible").get<bool>();
    c.face_angle_deg = jc.at("face_angle_deg").get<double>();
    for (const auto& p : jc.at("face_points_px"))
      c.face_points_px.emplace_back(num(p.at(0)), num(p.at(1)));
    t.cameras.push_back(std::move(c));
  }
  return t;
}

}  // namespace roomcast

#include "scene/person.hpp"

#include <cmath>

#include "scene/scene_math.hpp"

namespace roomcast::scene {

namespace {

// Face features, as (azimuth, elevation) in radians on the unit head sphere. Azimuth is
// positive towards the person's right.
constexpr double kEyeAz = 0.40, kEyeEl = 0.06, kEyeHalfAz = 0.13, kEyeHalfEl = 0.05;
constexpr double kMouthEl = -0.42, kMouthHalfAz = 0.25;

// The head-frame point at (azimuth, elevation) on the head ellipsoid's surface.
cv::Vec3d headLocalPoint(double az, double el) {
  return {kHeadSemiAxes[0] * std::sin(az) * std::cos(el),
          kHeadSemiAxes[1] * std::cos(az) * std::cos(el), kHeadSemiAxes[2] * std::sin(el)};
}

cv::Vec3d headToWorld(const PersonPose& p, const cv::Vec3d& local) {
  return p.head_centre + p.right * local[0] + p.facing * local[1] + p.up * local[2];
}

}  // namespace

cv::Vec3d materialAlbedo(const PersonLook& look, Material material) {
  switch (material) {
    case Material::kHead:
    case Material::kSkin:
      break;
    case Material::kShirt:
      return look.shirt;
    case Material::kTrousers:
      return look.trousers;
    case Material::kShoes:
      return look.shoes;
  }
  return look.skin;
}

void setHeadFrame(PersonPose& p) {
  p.facing = {std::cos(p.yaw) * std::cos(p.pitch), std::sin(p.yaw) * std::cos(p.pitch),
              std::sin(p.pitch)};
  p.right = cv::normalize(p.facing.cross(cv::Vec3d(0, 0, 1)));
  p.up = p.right.cross(p.facing);
}

std::vector<cv::Vec3d> facePoints(const PersonPose& p) {
  return {headToWorld(p, headLocalPoint(-(kEyeAz + kEyeHalfAz), kEyeEl)),
          headToWorld(p, headLocalPoint(-(kEyeAz - kEyeHalfAz), kEyeEl)),
          headToWorld(p, headLocalPoint(kEyeAz - kEyeHalfAz, kEyeEl)),
          headToWorld(p, headLocalPoint(kEyeAz + kEyeHalfAz, kEyeEl)),
          headToWorld(p, headLocalPoint(-kMouthHalfAz, kMouthEl)),
          headToWorld(p, headLocalPoint(kMouthHalfAz, kMouthEl))};
}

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

void addPerson(std::vector<Primitive>& out, const PersonPose& p, const PersonLook& look,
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
  // The head comes first: the truth relies on it.
  ellipsoid(p.head_centre, p.right, p.facing, p.up, kHeadSemiAxes, Material::kHead);
  capsule(base + z * (1.42 * s), p.head_centre - p.up * 0.07, 0.052, Material::kSkin);
  ellipsoid(base + z * (1.19 * s), br, bf, z, {0.185, 0.115, 0.32 * s}, Material::kShirt);
  capsule(base + z * (1.40 * s) - br * 0.15, base + z * (1.40 * s) + br * 0.15, 0.075,
          Material::kShirt);
  ellipsoid(base + z * (0.90 * s), br, bf, z, {0.17, 0.11, 0.12}, Material::kTrousers);
  const double swing = std::sin(p.walk_phase) * p.walk_amount;
  for (int side : {-1, 1}) {
    const cv::Vec3d shoulder = base + z * (1.39 * s) + br * (0.2 * side);
    const cv::Vec3d hand = base + z * (0.86 * s) + br * (0.23 * side) + bf * (-0.12 * side * swing);
    capsule(shoulder, hand, 0.05, Material::kShirt);
    ellipsoid(hand - z * 0.03, br, bf, z, {0.045, 0.045, 0.05}, Material::kSkin);
    const cv::Vec3d hip = base + z * (0.88 * s) + br * (0.09 * side);
    const cv::Vec3d ankle = base + z * 0.1 + br * (0.1 * side) + bf * (0.2 * side * swing);
    capsule(hip, ankle, 0.068, Material::kTrousers);
    capsule(ankle - bf * 0.03 - z * 0.05, ankle + bf * 0.12 - z * 0.05, 0.05, Material::kShoes);
  }
}

}  // namespace roomcast::scene

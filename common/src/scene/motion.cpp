#include "scene/motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "scene/scene_math.hpp"

namespace roomcast::scene {

namespace {

struct PathKey {
  double t, x, y;
};
constexpr std::array<PathKey, 6> kPath{{{0, 2.0, 1.5},
                                        {6, 3.6, 1.4},
                                        {9, 3.6, 1.4},
                                        {13.5, 5.5, 1.5},
                                        {17, 5.5, 1.5},
                                        {20, 2.0, 1.5}}};
// The corners path: into the front left corner (out of the left and back cameras' views),
// along the board, into the front right corner (out of the right and back cameras' views),
// back to the start.
constexpr std::array<PathKey, 8> kCornersPath{{{0, 2.0, 1.5},
                                               {3, 0.45, 0.75},
                                               {5, 0.45, 0.75},
                                               {8.5, 3.6, 1.4},
                                               {10.5, 3.6, 1.4},
                                               {14, 7.55, 0.75},
                                               {16, 7.55, 0.75},
                                               {20, 2.0, 1.5}}};

template <std::size_t N>
PathPoint walk(const std::array<PathKey, N>& path, double tau, double x_scale) {
  double walked = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const PathKey& a = path[i];
    const PathKey& b = path[i + 1];
    const double dx = (b.x - a.x) * x_scale, dy = b.y - a.y;
    const double len = std::hypot(dx, dy);
    if (tau <= b.t || i + 2 == path.size()) {
      const double s = std::clamp((tau - a.t) / (b.t - a.t), 0.0, 1.0);
      const double e = smoothstep(s);
      const double de = 6.0 * s * (1.0 - s) / (b.t - a.t);
      PathPoint m;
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

// Head orientation holds: look at camera `target` (an index into the camera list, modulo
// its size), or at the board (-1), from `begin` to `end`; turn smoothly in between.
struct Hold {
  double begin, end;
  int target;
};
constexpr std::array<Hold, 5> kHolds{
    {{-0.5, 5.5, 0}, {6.5, 10.5, 1}, {11.5, 13.0, -1}, {14.0, 18.5, 2}, {19.5, 25.5, 0}}};

}  // namespace

PathPoint pathAt(double tau, double x_scale, LecturerPath path) {
  tau = std::fmod(tau, kPathPeriod);
  if (tau < 0) tau += kPathPeriod;
  return path == LecturerPath::kCorners ? walk(kCornersPath, tau, x_scale)
                                        : walk(kPath, tau, x_scale);
}

Motion::Motion(double x_scale, std::vector<cv::Vec3d> camera_centres, double distractor_phase,
               LecturerPath lecturer_path, DistractorPath distractor_path)
    : x_scale_(x_scale),
      centres_(std::move(camera_centres)),
      distractor_phase_(distractor_phase),
      lecturer_path_(lecturer_path),
      distractor_path_(distractor_path) {}

std::pair<double, double> Motion::lookAt(const cv::Vec3d& head, int target) const {
  if (target < 0 || centres_.empty()) return {-kPi / 2, 6 * kDeg};
  const cv::Vec3d d = centres_[static_cast<std::size_t>(target) % centres_.size()] - head;
  return {std::atan2(d[1], d[0]), std::atan2(d[2], std::hypot(d[0], d[1]))};
}

cv::Vec3d Motion::lecturerHead(double tau) const {
  const PathPoint m = pathAt(tau, x_scale_, lecturer_path_);
  const double walk = std::clamp(m.speed / 0.4, 0.0, 1.0);
  const double bob = 0.012 * walk * std::abs(std::sin(2 * kPi * m.distance / 1.3));
  return {m.x, m.y, kLecturer.height_m + bob};
}

PersonPose Motion::lecturer(double tau) const {
  PersonPose p;
  const PathPoint m = pathAt(tau, x_scale_, lecturer_path_);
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

PersonPose Motion::distractor(double tau) const {
  PersonPose p;
  const double ph = distractor_phase_;
  if (distractor_path_ == DistractorPath::kCrossing) {
    // Across the room at y = 2.0 m (between the lecturer and the side and back cameras,
    // right of the pillar; a head taller, so that it hides the lecturer's from above) and
    // back once per loop, eased at the ends; looking where they walk, the head turning now
    // and then.
    const double x0 = 2.4 * x_scale_, x1 = 7.3 * x_scale_;
    const double c = std::cos(2 * kPi * tau / kPathPeriod + ph);
    const double dc = -std::sin(2 * kPi * tau / kPathPeriod + ph) * 2 * kPi / kPathPeriod;
    const double vx = 0.5 * (x1 - x0) * dc;
    p.walk_amount = std::clamp(std::abs(vx) / 0.4, 0.0, 1.0);
    // A whole number of strides per loop (about 1.3 m each over the 2 x 6.2 m walked and the
    // turns), so that the loop stays seamless.
    p.walk_phase = 15 * (2 * kPi * tau / kPathPeriod + ph);
    const double bob = 0.012 * p.walk_amount * std::abs(std::sin(p.walk_phase));
    p.head_centre = {x0 + 0.5 * (x1 - x0) * (1 + c), 2.0, kLecturerLike.height_m + bob};
    const double heading = vx >= 0 ? 0.0 : kPi;
    p.yaw = wrapPi(heading + (vx >= 0 ? -1 : 1) * 35 * kDeg * std::sin(2 * kPi * tau / 5.0 + ph));
    p.pitch = 3 * kDeg * std::sin(2 * kPi * tau / 4.0 + ph);
    setHeadFrame(p);
    p.body_yaw = heading;
    return p;
  }
  const double x = 6.6 * x_scale_ + 0.12 * std::sin(2 * kPi * tau / 10.0 + ph);
  const double y = 0.9 + 0.05 * std::sin(2 * kPi * tau / 5.0 + ph);
  p.head_centre = {x, y, kDistractor.height_m};
  p.yaw = (110 + 35 * std::sin(2 * kPi * tau / (20.0 / 3.0) + ph)) * kDeg;
  p.pitch = 4 * kDeg * std::sin(2 * kPi * tau / 4.0 + ph);
  setHeadFrame(p);
  p.body_yaw = 100 * kDeg;
  return p;
}

}  // namespace roomcast::scene

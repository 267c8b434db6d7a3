#pragma once
// Small maths of the synthetic classroom: angle constants, the smoothstep ease, angle
// wrapping and the per-channel colour arithmetic (BGR, 0..255) the room and the people share.
// Pure computation, no state: callable from any thread. Inline, as the render's inner loops
// use them.

#include <algorithm>

#include <opencv2/core.hpp>

namespace roomcast::scene {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// 3 s^2 - 2 s^3 of s clamped to [0, 1].
inline double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

// The angle a (radians) brought into [-pi, pi].
inline double wrapPi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

inline cv::Vec3d lerp(const cv::Vec3d& a, const cv::Vec3d& b, double s) {
  return a + (b - a) * s;
}

// Per-channel product (an albedo times a camera's colour gain).
inline cv::Vec3d mul(const cv::Vec3d& a, const cv::Vec3d& b) {
  return {a[0] * b[0], a[1] * b[1], a[2] * b[2]};
}

inline cv::Vec3d clampColour(const cv::Vec3d& c) {
  return {std::clamp(c[0], 0.0, 255.0), std::clamp(c[1], 0.0, 255.0), std::clamp(c[2], 0.0, 255.0)};
}

}  // namespace roomcast::scene

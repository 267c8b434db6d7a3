#pragma once
// Reliability-weighted rigid fit (weighted Kabsch / Umeyama without scale): the pose that
// minimises sum_i w_i |R a_i + t - b_i|^2. This is the minimum-energy state of the seed's
// "virtual springs" (Matsumoto et al., §4.2): a spring of stiffness w_i between model
// feature a_i and measurement b_i. Units are the caller's (metres in roomcast). Pure
// computation, thread-safe.

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast::headpose {

inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// x_world = R * x_model + t.
struct RigidTransform {
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t{0, 0, 0};
  cv::Vec3d apply(const cv::Vec3d& p) const { return R * p + t; }
};

// nullopt when the sizes differ, any used value is not finite, fewer than 3 points have
// a positive weight, or the weighted points are (nearly) collinear (the rotation about
// their line is undetermined). Non-positive or NaN weights drop that point.
std::optional<RigidTransform> fitRigid(const std::vector<cv::Vec3d>& model,
                                       const std::vector<cv::Vec3d>& measured,
                                       const std::vector<double>& weights);

// Rotation angle (degrees) of a^T b: the geodesic distance between two rotations.
double rotationAngleDeg(const cv::Matx33d& a, const cv::Matx33d& b);

}  // namespace roomcast::headpose

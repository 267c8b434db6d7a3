// Weighted Kabsch (see rigid_fit.hpp): centroids, weighted cross-covariance, SVD with the
// reflection fix. Eigen for the 3x3 SVD.
#include "roomcast/headpose/rigid_fit.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace roomcast::headpose {

namespace {

bool finite(const cv::Vec3d& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

std::optional<RigidTransform> fitRigid(const std::vector<cv::Vec3d>& model,
                                       const std::vector<cv::Vec3d>& measured,
                                       const std::vector<double>& weights) {
  if (model.size() != measured.size() || model.size() != weights.size()) return std::nullopt;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  double wsum = 0;
  int used = 0;
  auto usable = [&](std::size_t i) {
    return std::isfinite(weights[i]) && weights[i] > 0 && finite(model[i]) && finite(measured[i]);
  };
  for (std::size_t i = 0; i < model.size(); ++i) {
    if (!usable(i)) continue;
    ca += weights[i] * Eigen::Vector3d(model[i][0], model[i][1], model[i][2]);
    cb += weights[i] * Eigen::Vector3d(measured[i][0], measured[i][1], measured[i][2]);
    wsum += weights[i];
    ++used;
  }
  if (used < 3 || wsum <= 0) return std::nullopt;
  ca /= wsum;
  cb /= wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero(), S = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < model.size(); ++i) {
    if (!usable(i)) continue;
    const Eigen::Vector3d a = Eigen::Vector3d(model[i][0], model[i][1], model[i][2]) - ca;
    const Eigen::Vector3d b = Eigen::Vector3d(measured[i][0], measured[i][1], measured[i][2]) - cb;
    H += weights[i] * a * b.transpose();
    S += weights[i] * a * a.transpose();
  }
  // Collinear model points: the scatter has one dominant direction only.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev[2] > 0) || ev[1] < 1e-6 * ev[2]) return std::nullopt;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((V * U.transpose()).determinant() < 0) D(2, 2) = -1;  // a reflection is not a pose
  const Eigen::Matrix3d R = V * D * U.transpose();
  const Eigen::Vector3d t = cb - R * ca;
  if (!R.allFinite() || !t.allFinite()) return std::nullopt;
  RigidTransform out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.R(r, c) = R(r, c);
    out.t[r] = t[r];
  }
  return out;
}

double rotationAngleDeg(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a.t() * b;
  const double c = std::clamp((cv::trace(d) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

}  // namespace roomcast::headpose

// Weighted rigid fit (weighted Kabsch): exact recovery, weights, degenerate input.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "roomcast/headpose/rigid_fit.hpp"

using namespace roomcast::headpose;

namespace {

cv::Matx33d rot(const cv::Vec3d& w) {
  cv::Matx33d R;
  cv::Rodrigues(w, R);
  return R;
}

std::vector<cv::Vec3d> facePoints() {
  return {{-0.04, 0.08, 0.01}, {-0.015, 0.09, 0.01},  {0.015, 0.09, 0.01},
          {0.04, 0.08, 0.01},  {-0.025, 0.09, -0.05}, {0.025, 0.09, -0.05}};
}

}  // namespace

TEST(RigidFit, RecoversAKnownPose) {
  const auto a = facePoints();
  const cv::Matx33d R = rot({0.3, -0.5, 1.2});
  const cv::Vec3d t{4.0, 1.5, 1.6};
  std::vector<cv::Vec3d> b;
  for (const auto& p : a) b.push_back(R * p + t);
  const auto fit = fitRigid(a, b, std::vector<double>(a.size(), 1.0));
  ASSERT_TRUE(fit);
  EXPECT_LT(rotationAngleDeg(fit->R, R), 1e-6);
  EXPECT_LT(cv::norm(fit->t - t), 1e-9);
  EXPECT_NEAR(cv::determinant(fit->R), 1.0, 1e-9);
}

TEST(RigidFit, AZeroWeightSpringIgnoresAnOutlier) {
  const auto a = facePoints();
  const cv::Matx33d R = rot({0, 0, 0.7});
  const cv::Vec3d t{1, 2, 3};
  std::vector<cv::Vec3d> b;
  for (const auto& p : a) b.push_back(R * p + t);
  b[2] += cv::Vec3d(0.05, -0.03, 0.02);  // a failed match
  std::vector<double> w(a.size(), 0.9);
  const auto equal = fitRigid(a, b, w);
  w[2] = 0;
  const auto weighted = fitRigid(a, b, w);
  ASSERT_TRUE(equal && weighted);
  EXPECT_GT(rotationAngleDeg(equal->R, R), 1.0);
  EXPECT_LT(rotationAngleDeg(weighted->R, R), 1e-6);
  EXPECT_LT(cv::norm(weighted->t - t), 1e-9);
}

TEST(RigidFit, DegenerateInputHasNoPose) {
  const auto a = facePoints();
  std::vector<cv::Vec3d> b = a;
  // Size mismatch.
  EXPECT_FALSE(fitRigid(a, b, {1, 1, 1}));
  // Fewer than three usable points.
  EXPECT_FALSE(fitRigid(a, b, {1, 1, 0, 0, 0, 0}));
  // Collinear points: the roll about their line is undetermined.
  const std::vector<cv::Vec3d> line{{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}};
  EXPECT_FALSE(fitRigid(line, line, {1, 1, 1, 1}));
  // NaN measurements and weights drop the point; all NaN: no pose.
  b[0][1] = std::nan("");
  std::vector<double> w(a.size(), 1.0);
  w[1] = std::nan("");
  const auto fit = fitRigid(a, b, w);
  ASSERT_TRUE(fit);
  EXPECT_LT(rotationAngleDeg(fit->R, cv::Matx33d::eye()), 1e-6);
  const std::vector<cv::Vec3d> nans(a.size(), cv::Vec3d(std::nan(""), 0, 0));
  EXPECT_FALSE(fitRigid(a, nans, std::vector<double>(a.size(), 1.0)));
}

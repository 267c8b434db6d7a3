// Camera model and multi-view geometry on exact synthetic geometry (errors < 1e-6), and
// calibration files in the formats OpenCV's own calibration samples write.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "roomcast/common/camera.hpp"

using roomcast::CameraModel;
using roomcast::Line2d;

namespace {

constexpr double kTol = 1e-6;
const std::string kOpenCvData = "/usr/share/doc/opencv-doc/examples/data/";

// Four cameras around a 6 m x 4 m room looking at its middle, with real-looking lenses.
std::vector<CameraModel> roomCameras() {
  std::vector<CameraModel> cams{
      roomcast::lookAtCamera("front", {3.0, -0.2, 2.5}, {3.0, 2.0, 1.2}, 70, {640, 480}),
      roomcast::lookAtCamera("left", {0.2, 2.0, 2.2}, {3.0, 2.0, 1.0}, 60, {640, 480}),
      roomcast::lookAtCamera("corner", {5.8, 3.8, 2.6}, {3.0, 2.0, 1.0}, 62, {1280, 960}),
      roomcast::lookAtCamera("back", {3.5, 4.2, 1.8}, {3.0, 1.0, 1.0}, 65, {800, 600})};
  cams[0].distortion = {-0.26, 0.07, 0.0012, -0.0007, 0.02};
  cams[1].distortion = {-0.12, 0.03, 0, 0};
  cams[2].distortion = {-0.25, -0.12, 0, 0, 0, 0, 0, -0.4};  // rational (stereo_calib sample)
  cams[2].K(0, 2) += 7.5;                                    // principal point off centre
  cams[3].distortion = {0.05, -0.02, 0.001, 0.002,  0.0,   0.01,
                        0.0,  0.0,   0.002, -0.001, 0.001, 0.0005};
  return cams;
}

// Seeded world points inside the room's working volume.
std::vector<cv::Vec3d> roomPoints(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(2.0, 4.0), y(1.3, 2.7), z(0.5, 1.9);
  std::vector<cv::Vec3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(x(rng), y(rng), z(rng));
  return pts;
}

// Ideal (undistorted) pinhole pixel of a world point.
cv::Point2d idealPixel(const CameraModel& c, const cv::Vec3d& X) {
  const cv::Vec4d Xh(X[0], X[1], X[2], 1.0);
  const cv::Vec3d x = c.projection() * Xh;
  return {x[0] / x[2], x[1] / x[2]};
}

// cv::projectPoints with the camera's own pose: the reference for project().
cv::Point2d opencvProject(const CameraModel& c, const cv::Vec3d& X) {
  cv::Vec3d rvec;
  cv::Rodrigues(c.R, rvec);
  std::vector<cv::Point3d> in{cv::Point3d(X[0], X[1], X[2])};
  std::vector<cv::Point2d> out;
  cv::projectPoints(in, rvec, c.t, c.K, c.distortion, out);
  return out[0];
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("roomcast_test_camera_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void expectSameCamera(const CameraModel& a, const CameraModel& b) {
  EXPECT_EQ(a.image_size, b.image_size);
  EXPECT_LT(cv::norm(a.K, b.K), 1e-12);
  EXPECT_LT(cv::norm(a.R, b.R), 1e-12);
  EXPECT_LT(cv::norm(a.t, b.t), 1e-12);
  ASSERT_EQ(a.distortion.size(), b.distortion.size());
  for (std::size_t i = 0; i < a.distortion.size(); ++i)
    EXPECT_DOUBLE_EQ(a.distortion[i], b.distortion[i]);
}

}  // namespace

TEST(CameraModel, ProjectMatchesOpenCvForEveryDistortionModel) {
  auto cams = roomCameras();
  CameraModel tilted = cams[3];
  tilted.distortion = {-0.1, 0.02, 0.001, -0.001, 0.003, 0, 0, 0, 0, 0, 0, 0, 0.02, -0.015};
  cams.push_back(tilted);
  for (const auto& c : cams) {
    for (const auto& X : roomPoints(50)) {
      auto p = c.project(X);
      ASSERT_TRUE(p) << c.id;
      const cv::Point2d ref = opencvProject(c, X);
      EXPECT_LT(cv::norm(*p - ref), kTol)
          << c.id << " with " << c.distortion.size() << " coefficients";
    }
  }
}

TEST(CameraModel, PointBehindCameraDoesNotProject) {
  const auto cam = roomcast::lookAtCamera("c", {0, 0, 1}, {1, 0, 1}, 60, {640, 480});
  EXPECT_FALSE(cam.project({-1, 0, 1}));
  EXPECT_TRUE(cam.project({2, 0.1, 1}));
}

TEST(CameraModel, LookAtPutsTargetAtPrincipalPointAndUpIsUp) {
  const auto cam = roomcast::lookAtCamera("c", {1, -3, 2}, {1, 2, 1}, 60, {640, 480});
  auto centre = cam.project({1, 2, 1});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x, 319.5, kTol);
  EXPECT_NEAR(centre->y, 239.5, kTol);
  auto above = cam.project({1, 2, 1.5});
  ASSERT_TRUE(above);
  EXPECT_LT(above->y, centre->y);  // higher in the world = higher in the image
  EXPECT_LT(cv::norm(cam.centre() - cv::Vec3d(1, -3, 2)), kTol);
  // 60 degrees horizontal field of view: the image edge is 30 degrees off axis.
  EXPECT_NEAR(cam.K(0, 0), 320.0 / std::tan(CV_PI / 6), kTol);
}

TEST(CameraModel, DistortionRoundTrip) {
  auto cams = roomCameras();
  CameraModel tilted = cams[3];
  tilted.distortion = {-0.1, 0.02, 0.001, -0.001, 0.003, 0, 0, 0, 0, 0, 0, 0, 0.02, -0.015};
  cams.push_back(tilted);
  for (const auto& c : cams) {
    double worst = 0;
    for (int v = 0; v <= 10; ++v) {
      for (int u = 0; u <= 10; ++u) {
        const cv::Point2d ideal(c.image_size.width * u / 10.0, c.image_size.height * v / 10.0);
        const cv::Point2d back = c.undistortPixel(c.distortPixel(ideal));
        worst = std::max(worst, cv::norm(back - ideal));
        const cv::Point2d px = c.distortPixel(c.undistortPixel(ideal));
        worst = std::max(worst, cv::norm(px - ideal));
      }
    }
    EXPECT_LT(worst, kTol) << c.id << " with " << c.distortion.size() << " coefficients";
  }
}

TEST(CameraModel, RayThroughPixelPassesThroughThePoint) {
  for (const auto& c : roomCameras()) {
    for (const auto& X : roomPoints(20)) {
      const cv::Vec3d d = c.rayDirection(*c.project(X));
      const cv::Vec3d toX = X - c.centre();
      EXPECT_LT(cv::norm(d.cross(toX / cv::norm(toX))), kTol) << c.id;
      EXPECT_GT(d.dot(toX), 0);
    }
  }
}

TEST(Geometry, FundamentalMatrixSatisfiesEpipolarConstraint) {
  const auto cams = roomCameras();
  for (std::size_t a = 0; a < cams.size(); ++a) {
    for (std::size_t b = 0; b < cams.size(); ++b) {
      if (a == b) continue;
      const cv::Matx33d F = roomcast::fundamentalMatrix(cams[a], cams[b]);
      EXPECT_NEAR(cv::norm(F), 1.0, 1e-12);
      EXPECT_NEAR(cv::determinant(F), 0.0, 1e-12);  // rank 2
      for (const auto& X : roomPoints(30)) {
        const cv::Point2d xa = idealPixel(cams[a], X), xb = idealPixel(cams[b], X);
        const double algebraic = cv::Vec3d(xb.x, xb.y, 1).dot(F * cv::Vec3d(xa.x, xa.y, 1));
        EXPECT_NEAR(algebraic, 0.0, 1e-9);
        // Geometric form: x_b lies on the line F x_a, x_a on the line F^T x_b.
        EXPECT_LT(roomcast::pointLineDistance(roomcast::epipolarLine(F, xa), xb), kTol);
        EXPECT_LT(roomcast::pointLineDistance(roomcast::epipolarLine(F.t(), xb), xa), kTol);
      }
    }
  }
}

TEST(Geometry, FundamentalMatrixEqualsTheProjectionMatrixFormula) {
  // Hartley & Zisserman (9.1): F = [e_b]x P_b P_a^+, with e_b = P_b C_a, independent of the
  // relative-pose formula the library uses.
  const auto cams = roomCameras();
  const CameraModel &a = cams[0], &b = cams[2];
  cv::Mat Pa(a.projection()), Pb(b.projection()), Pa_pinv;
  cv::invert(Pa, Pa_pinv, cv::DECOMP_SVD);
  const cv::Vec3d Ca = a.centre();
  const cv::Vec3d e = b.projection() * cv::Vec4d(Ca[0], Ca[1], Ca[2], 1.0);
  const cv::Matx33d ex(0, -e[2], e[1], e[2], 0, -e[0], -e[1], e[0], 0);
  cv::Matx33d Fh = ex * cv::Matx33d(cv::Mat(Pb * Pa_pinv));
  Fh *= 1.0 / cv::norm(Fh);
  const cv::Matx33d F = roomcast::fundamentalMatrix(a, b);
  if (F.dot(Fh) < 0) Fh *= -1.0;  // F is defined up to scale and sign
  EXPECT_LT(cv::norm(F - Fh), 1e-9);
}

TEST(Geometry, EpipolarLinesOfDistortedPixelsContainTheIdealProjections) {
  const auto cams = roomCameras();
  for (const auto& X : roomPoints(30)) {
    const cv::Point2d pa = *cams[0].project(X);  // what a detector sees: distorted
    for (std::size_t b = 1; b < cams.size(); ++b) {
      const Line2d l = roomcast::epipolarLine(cams[0], cams[b], pa);
      EXPECT_NEAR(l.a * l.a + l.b * l.b, 1.0, 1e-12);
      EXPECT_LT(roomcast::pointLineDistance(l, idealPixel(cams[b], X)), kTol);
      // ... and in the distorted image, the undistorted detection of the projection.
      EXPECT_LT(roomcast::pointLineDistance(l, cams[b].undistortPixel(*cams[b].project(X))), kTol);
    }
  }
}

TEST(Geometry, PointLineDistanceAndIntersection) {
  const Line2d vertical{1, 0, -3};                              // x = 3
  const Line2d diagonal{-std::sqrt(0.5), std::sqrt(0.5), 0.0};  // y = x
  EXPECT_NEAR(roomcast::pointLineDistance(vertical, {5, 7}), 2.0, 1e-12);
  EXPECT_NEAR(roomcast::pointLineDistance(diagonal, {1, 0}), std::sqrt(0.5), 1e-12);
  auto p = roomcast::intersectLines(vertical, diagonal);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x, 3, 1e-12);
  EXPECT_NEAR(p->y, 3, 1e-12);
  EXPECT_FALSE(roomcast::intersectLines(vertical, Line2d{1, 0, -8}));  // parallel
  EXPECT_FALSE(roomcast::intersectLines(vertical, vertical));
}

TEST(Geometry, EpipolarLinesFromTwoViewsIntersectAtTheThirdViewsProjection) {
  const auto cams = roomCameras();
  for (const auto& X : roomPoints(20)) {
    const Line2d l0 = roomcast::epipolarLine(cams[0], cams[3], *cams[0].project(X));
    const Line2d l1 = roomcast::epipolarLine(cams[1], cams[3], *cams[1].project(X));
    auto p = roomcast::intersectLines(l0, l1);
    ASSERT_TRUE(p);
    EXPECT_LT(cv::norm(*p - idealPixel(cams[3], X)), kTol);
  }
}

TEST(Geometry, TriangulationOfNViewsRecoversThePoint) {
  const auto cams = roomCameras();
  for (const auto& X : roomPoints(50)) {
    for (std::size_t n = 2; n <= cams.size(); ++n) {
      std::vector<CameraModel> views(cams.begin(), cams.begin() + static_cast<long>(n));
      std::vector<cv::Point2d> pixels;
      for (const auto& c : views) pixels.push_back(*c.project(X));
      auto Y = roomcast::triangulate(views, pixels);
      ASSERT_TRUE(Y);
      EXPECT_LT(cv::norm(*Y - X), kTol) << n << " views";
      EXPECT_LT(roomcast::reprojectionRms(views, pixels, *Y), kTol);
    }
  }
}

TEST(Geometry, TriangulationNeedsTwoMatchingViews) {
  const auto cams = roomCameras();
  const cv::Vec3d X(3, 2, 1);
  EXPECT_FALSE(roomcast::triangulate({cams[0]}, {*cams[0].project(X)}));
  EXPECT_FALSE(roomcast::triangulate({cams[0], cams[1]}, {*cams[0].project(X)}));
}

TEST(Geometry, ReprojectionRmsMeasuresPixelError) {
  const auto cams = roomCameras();
  const cv::Vec3d X(3, 2, 1);
  std::vector<cv::Point2d> pixels{*cams[0].project(X) + cv::Point2d(3, 4),
                                  *cams[1].project(X) + cv::Point2d(0, 0)};
  // Errors of 5 px and 0 px: RMS = sqrt(25 / 2).
  EXPECT_NEAR(roomcast::reprojectionRms({cams[0], cams[1]}, pixels, X), std::sqrt(12.5), 1e-9);
}

TEST(CalibrationFile, SaveLoadRoundTrip) {
  for (const auto& c : roomCameras()) {
    const std::string path = tempPath(c.id + ".yml");
    roomcast::saveCamera(c, path);
    const CameraModel back = roomcast::loadCamera(path);
    EXPECT_EQ(back.id, c.id);
    expectSameCamera(back, c);
    const CameraModel renamed = roomcast::loadCamera(path, "other");
    EXPECT_EQ(renamed.id, "other");
    const CameraModel parsed = roomcast::parseCamera(roomcast::cameraToYaml(c));
    expectSameCamera(parsed, c);
    std::remove(path.c_str());
  }
}

TEST(CalibrationFile, CameraWithoutDistortionRoundTripsAsNone) {
  const auto cam = roomcast::lookAtCamera("c", {1, -3, 2}, {1, 2, 1}, 60, {640, 480});
  const CameraModel back = roomcast::parseCamera(roomcast::cameraToYaml(cam));
  EXPECT_TRUE(back.distortion.empty());  // written as five zeros, read back as none
  expectSameCamera(back, cam);
}

TEST(CalibrationFile, SingleCameraInOpenCvCalibrationSampleFormat) {
  // What OpenCV's calibration sample writes (plus its extra keys, which are ignored).
  const std::string path = tempPath("single.yml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "calibration_time"
       << "Mon Jan  1 00:00:00 2024"
       << "nframes" << 13;
    fs << "image_width" << 640 << "image_height" << 480 << "board_width" << 9 << "board_height" << 6
       << "square_size" << 0.025 << "flags" << 0;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(535.9, 0, 342.3, 0, 535.9, 235.6, 0, 0, 1));
    fs << "distortion_coefficients"
       << (cv::Mat_<double>(5, 1) << -0.266, -0.0386, 0.00178, -0.00028, 0.238);
    fs << "avg_reprojection_error" << 0.39;
  }
  const CameraModel c = roomcast::loadCamera(path, "cam1");
  EXPECT_EQ(c.id, "cam1");
  EXPECT_EQ(c.image_size, cv::Size(640, 480));
  EXPECT_DOUBLE_EQ(c.K(0, 0), 535.9);
  EXPECT_DOUBLE_EQ(c.K(1, 2), 235.6);
  ASSERT_EQ(c.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c.distortion[4], 0.238);
  EXPECT_LT(cv::norm(c.R, cv::Matx33d::eye()), 1e-15);  // no pose: at the world origin
  EXPECT_LT(cv::norm(c.t), 1e-15);
  std::remove(path.c_str());
}

TEST(CalibrationFile, RodriguesRotationAndSequenceTranslation) {
  const cv::Vec3d rvec(0.3, -0.2, 0.1);
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  const std::string text =
      "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "rvec: [ 0.3, -0.2, 0.1 ]\ntvec: [ 0.5, 0.25, 2.0 ]\n";
  const CameraModel c = roomcast::parseCamera(text, "c");
  EXPECT_LT(cv::norm(c.R, R), 1e-12);
  EXPECT_LT(cv::norm(c.t - cv::Vec3d(0.5, 0.25, 2.0)), 1e-15);
  EXPECT_EQ(c.image_size, cv::Size(640, 480));  // from the principal point
}

TEST(CalibrationFile, StereoFileInOpenCvStereoCalibSampleFormat) {
  // Exact geometry: the right camera of a pair, the left one at the origin.
  const auto cams = roomCameras();
  CameraModel left = cams[0], right = cams[1];
  left.distortion = {-0.25, -0.12, 0, 0, 0, 0, 0, -0.39, 0, 0, 0, 0, 0, 0};
  right.distortion = {-0.26, -0.01, 0, 0, 0, 0, 0, -0.19, 0, 0, 0, 0, 0, 0};
  const cv::Matx33d R = right.R * left.R.t();
  const cv::Vec3d T = right.t - R * left.t;

  // One merged file, and the intrinsics.yml + extrinsics.yml pair the sample writes.
  const std::string merged = tempPath("stereo.yml"), intr = tempPath("intrinsics.yml"),
                    extr = tempPath("extrinsics.yml");
  {
    cv::FileStorage fs(merged, cv::FileStorage::WRITE);
    fs << "M1" << cv::Mat(left.K) << "D1" << cv::Mat(left.distortion).t() << "M2"
       << cv::Mat(right.K) << "D2" << cv::Mat(right.distortion).t() << "R" << cv::Mat(R) << "T"
       << cv::Mat(T);
    cv::FileStorage fi(intr, cv::FileStorage::WRITE);
    fi << "M1" << cv::Mat(left.K) << "D1" << cv::Mat(left.distortion).t() << "M2"
       << cv::Mat(right.K) << "D2" << cv::Mat(right.distortion).t();
    cv::FileStorage fe(extr, cv::FileStorage::WRITE);
    fe << "R" << cv::Mat(R) << "T" << cv::Mat(T) << "R1" << cv::Mat(cv::Matx33d::eye());
  }
  for (const auto& [l, r] : {roomcast::loadStereo(merged), roomcast::loadStereo(intr, extr)}) {
    EXPECT_EQ(l.id, "left");
    EXPECT_EQ(r.id, "right");
    EXPECT_LT(cv::norm(l.K, left.K), 1e-12);
    EXPECT_LT(cv::norm(r.K, right.K), 1e-12);
    EXPECT_LT(cv::norm(l.R, cv::Matx33d::eye()), 1e-15);
    EXPECT_LT(cv::norm(l.t), 1e-15);
    EXPECT_LT(cv::norm(r.R, R), 1e-12);
    EXPECT_LT(cv::norm(r.t - T), 1e-12);
    ASSERT_EQ(r.distortion.size(), 14u);
    EXPECT_DOUBLE_EQ(r.distortion[7], -0.19);
    // No size stored (the sample does not): taken from the principal point.
    EXPECT_EQ(l.image_size, cv::Size(640, 480));
    // The pair has the original epipolar geometry.
    const cv::Matx33d F = roomcast::fundamentalMatrix(l, r);
    for (const auto& X : roomPoints(20)) {
      const cv::Vec3d Xl = left.R * X + left.t;  // the point in the left camera's frame
      auto pl = l.project(Xl);
      auto pr = r.project(Xl);
      ASSERT_TRUE(pl && pr);
      EXPECT_LT(cv::norm(*pr - *right.project(X)), kTol);
      EXPECT_LT(roomcast::pointLineDistance(roomcast::epipolarLine(F, l.undistortPixel(*pl)),
                                            r.undistortPixel(*pr)),
                kTol);
    }
  }
  for (const auto& p : {merged, intr, extr}) std::remove(p.c_str());
}

TEST(CalibrationFile, FilesWrittenByOpenCvSamplesOnThisMachine) {
  // Debian's opencv-doc ships the output of OpenCV's calibration sample (left_intrinsics.yml)
  // and the intrinsics half of its stereo_calib sample's (intrinsics.yml); extrinsics.yml,
  // the other half, is not in the package (Debian 12's opencv-doc 4.6): it is there only
  // where someone ran stereo_calib in that folder.
  if (!std::filesystem::exists(kOpenCvData + "left_intrinsics.yml"))
    GTEST_SKIP() << "opencv-doc example data not installed";
  const CameraModel single = roomcast::loadCamera(kOpenCvData + "left_intrinsics.yml");
  EXPECT_EQ(single.image_size, cv::Size(640, 480));
  EXPECT_NEAR(single.K(0, 0), 535.9, 0.1);
  EXPECT_EQ(single.distortion.size(), 5u);
  if (!std::filesystem::exists(kOpenCvData + "intrinsics.yml") ||
      !std::filesystem::exists(kOpenCvData + "extrinsics.yml"))
    GTEST_SKIP() << "no stereo_calib output (extrinsics.yml) in " << kOpenCvData
                 << "; the single-camera file was read";
  const auto [l, r] =
      roomcast::loadStereo(kOpenCvData + "intrinsics.yml", kOpenCvData + "extrinsics.yml");
  EXPECT_EQ(l.distortion.size(), 14u);
  EXPECT_NEAR(r.t[0], -0.0836, 1e-3);  // a 8.4 cm baseline along x
  // The right camera sits to the right of the left one.
  EXPECT_NEAR(r.centre()[0], 0.0836, 1e-3);
}

TEST(CalibrationFile, ErrorsNameTheFileAndTheKey) {
  try {
    roomcast::loadCamera("/nonexistent/cam.yml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cam.yml"), std::string::npos);
  }
  const std::string path = tempPath("nok.yml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "M1" << cv::Mat(cv::Matx33d::eye()) << "M2" << cv::Mat(cv::Matx33d::eye());
  }
  try {
    roomcast::loadCamera(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("camera_matrix"), std::string::npos) << msg;
    EXPECT_NE(msg.find("stereo"), std::string::npos) << msg;
  }
  try {
    roomcast::loadStereo(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing key D1"), std::string::npos) << e.what();
  }
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(cv::Matx33d::eye()) << "distortion_coefficients"
       << cv::Mat(std::vector<double>{0.1, 0.2, 0.3});
  }
  try {
    roomcast::loadCamera(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("distortion_coefficients has 3 numbers"),
              std::string::npos)
        << e.what();
  }
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(cv::Matx33d::eye()) << "rotation_matrix"
       << cv::Mat(cv::Matx33d(1, 0, 0, 0, 2, 0, 0, 0, 1));
  }
  try {
    roomcast::loadCamera(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rotation_matrix is not a rotation"), std::string::npos)
        << e.what();
  }
  { std::ofstream(path) << "this: is: not: [yaml\n"; }
  EXPECT_THROW(roomcast::loadCamera(path), std::runtime_error);
  std::remove(path.c_str());
}

// The calibration-vs-frame rule (fitCalibrationToFrame): within 2 % per axis the frame is a
// centred crop of the calibrated image, so a world point lands where the calibration puts it,
// shifted by half the difference; beyond that the calibration is refused, naming both sizes.
TEST(CalibrationFit, SameSizeIsUnchanged) {
  const CameraModel cam = roomCameras()[0];
  const auto fit = roomcast::fitCalibrationToFrame(cam, cam.image_size, "front.yml", "front.mp4");
  ASSERT_TRUE(fit.ok);
  EXPECT_FALSE(fit.adjusted);
  EXPECT_TRUE(fit.message.empty());
  EXPECT_EQ(fit.camera.K, cam.K);
}

TEST(CalibrationFit, SmallDifferenceIsACentredCrop) {
  CameraModel cam = roomcast::lookAtCamera("cam01", {1.5, -1.9, 1.9}, {0, 0, 1}, 35, {1088, 1920});
  cam.distortion = {-0.05, 0.15, -0.0001, 0.0006};
  const auto fit = roomcast::fitCalibrationToFrame(cam, {1080, 1920}, "cam01.yml", "cam01.mp4");
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_TRUE(fit.adjusted);
  EXPECT_EQ(fit.camera.image_size, cv::Size(1080, 1920));
  EXPECT_NEAR(fit.camera.K(0, 2), cam.K(0, 2) - 4.0, kTol);
  EXPECT_NEAR(fit.camera.K(1, 2), cam.K(1, 2), kTol);
  EXPECT_EQ(fit.camera.K(0, 0), cam.K(0, 0));
  EXPECT_EQ(fit.camera.distortion, cam.distortion);
  EXPECT_NE(fit.message.find("centred crop"), std::string::npos) << fit.message;
  // A point of the scene lands 4 px further left in the cropped frame, distortion included.
  for (const cv::Vec3d& p :
       {cv::Vec3d(0, 0, 1), cv::Vec3d(-0.5, 0.4, 1.7), cv::Vec3d(0.3, -0.2, 0)}) {
    const auto a = cam.project(p), b = fit.camera.project(p);
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(b->x, a->x - 4.0, 1e-6);
    EXPECT_NEAR(b->y, a->y, 1e-6);
  }
  // Larger than calibrated (a border): the principal point moves the other way.
  const auto wider = roomcast::fitCalibrationToFrame(cam, {1096, 1910}, "cam01.yml", "cam01.mp4");
  ASSERT_TRUE(wider.ok) << wider.message;
  EXPECT_NEAR(wider.camera.K(0, 2), cam.K(0, 2) + 4.0, kTol);
  EXPECT_NEAR(wider.camera.K(1, 2), cam.K(1, 2) - 5.0, kTol);
}

TEST(CalibrationFit, LargeDifferenceIsRefusedNamingCameraFilesAndSizes) {
  const CameraModel cam = roomcast::lookAtCamera("cam03", {0, 0, 2}, {0, 3, 1}, 60, {1088, 1920});
  for (const cv::Size bad : {cv::Size(544, 960), cv::Size(1920, 1088), cv::Size(1088, 1880),
                             cv::Size(1065, 1920), cv::Size(0, 0)}) {
    const auto fit =
        roomcast::fitCalibrationToFrame(cam, bad, "calib/cam03.yml", "videos/cam03.mp4");
    EXPECT_FALSE(fit.ok) << bad;
    for (const std::string& part :
         {std::string("cam03"), std::string("calib/cam03.yml"), std::string("videos/cam03.mp4"),
          std::string("1088x1920"), fmt::format("{}x{}", bad.width, bad.height)})
      EXPECT_NE(fit.message.find(part), std::string::npos) << fit.message << " lacks " << part;
  }
  // The limit itself: 2 % of 1920 is 38.4 px.
  EXPECT_TRUE(roomcast::fitCalibrationToFrame(cam, {1088, 1882}, "a", "b").ok);
  EXPECT_FALSE(roomcast::fitCalibrationToFrame(cam, {1088, 1881}, "a", "b").ok);
}

TEST(CalibrationFile, AMatrixDeclaringAHugeSizeIsRefusedBeforeOpenCvAllocatesIt) {
  // Found by fuzz_worker_messages: a WorkerConfig's calibration text declaring a 200000 x
  // 200000 matrix made OpenCV allocate 320 GB before reading its one value.
  const std::string text =
      "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 200000\n   cols: 200000\n   dt: d\n"
      "   data: [ 500. ]\n";
  try {
    roomcast::parseCamera(text, "c", "WorkerConfig");
    FAIL() << "parsed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix declares a 200000x200000 matrix"),
              std::string::npos)
        << e.what();
  }
  // A distortion vector of 14 coefficients is still a calibration.
  const std::string rational =
      "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 14\n   cols: 1\n   dt: d\n"
      "   data: [ 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 0. ]\n";
  EXPECT_NO_THROW(roomcast::parseCamera(rational, "c"));
}

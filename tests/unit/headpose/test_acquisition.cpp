// Automatic acquisition on the synthetic classroom. Stereo (two views with a detected face)
// never happens there: the frontal Haar cascade fires only within ~20 deg of a camera, and
// the classroom's cameras are 60-120 deg apart, so failures must say why; the monocular path
// (one frontal view + the colour trackers' head centre) acquires near the ground truth.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/face_detector.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/headpose/acquisition.hpp"

using namespace roomcast;
using namespace roomcast::headpose;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}

// Where the colour trackers' centre lies for this truth (ModelParams::colour_centre_in_head_m
// from the true head centre, in the true upright head frame).
cv::Vec3d colourCentreOf(const SceneTruth& t) {
  const cv::Vec3d off = ModelParams{}.colour_centre_in_head_m;
  const cv::Vec3d fw = cv::normalize(t.facing);
  const cv::Vec3d right = cv::normalize(fw.cross(cv::Vec3d(0, 0, 1))), up = right.cross(fw);
  return t.head_centre_m + right * off[0] + fw * off[1] + up * off[2];
}

// The acquired head frame's pitch, degrees.
double pitchDeg(const Acquisition& acq) {
  double yaw = 0, pitch = 0;
  yawPitchDeg(acq.pose, yaw, pitch);
  return pitch;
}

}  // namespace

TEST(Acquisition, AutomaticOnTheSyntheticClassroom) {
  const RoomConfig room =
      loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  UprightFaceDetector detector;
  for (std::uint64_t seed : {1}) {
    SyntheticScene scene(room, seed);
    const int a = scene.cameraIndex("cam2"), b = scene.cameraIndex("cam3");
    const std::vector<CameraModel> cams{scene.cameras()[a], scene.cameras()[b]};
    int tried = 0, ok = 0;
    for (std::int64_t f = 0; f < scene.frameCount(); f += 60) {
      std::vector<cv::Mat> frames(2);
      scene.render(f, a, frames[0]);
      scene.render(f, b, frames[1]);
      const SceneTruth t = scene.truth(f);
      ++tried;
      const Acquisition acq = acquireAutomatic(cams, frames, detector);
      if (!acq.ok) {
        EXPECT_FALSE(acq.error.empty());
        std::printf("seed %lu frame %ld: %s (angles %.0f %.0f)\n", seed, f, acq.error.c_str(),
                    t.cameras[a].face_angle_deg, t.cameras[b].face_angle_deg);
        continue;
      }
      ++ok;
      EXPECT_LT(cv::norm(acq.pose.t - t.head_centre_m), 0.05);
      const cv::Vec3d forward(acq.pose.R(0, 1), acq.pose.R(1, 1), acq.pose.R(2, 1));
      const double ang =
          std::acos(std::clamp(forward.dot(t.facing), -1.0, 1.0)) * 180 / 3.14159265358979;
      std::printf("seed %lu frame %ld: ok rms %.2f px, position %.3f m, forward %.1f deg\n", seed,
                  f, acq.reprojection_rms_px, cv::norm(acq.pose.t - t.head_centre_m), ang);
    }
    std::printf("seed %lu: %d of %d\n", seed, ok, tried);
  }
}

// One frontal view plus a head centre (in the product: the colour trackers' ellipses,
// triangulated; here the ground-truth ellipse centres of two cameras).
TEST(Acquisition, MonocularFromOneFrontalViewAndAHeadCentre) {
  const RoomConfig room =
      loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  SyntheticScene scene(room, 4);
  const int a = scene.cameraIndex("cam2"), b = scene.cameraIndex("cam3");
  const std::vector<CameraModel> cams{scene.cameras()[a], scene.cameras()[b]};
  UprightFaceDetector detector;
  int ok = 0, tried = 0;
  for (std::int64_t f = 190; f < 330; f += 10) {
    const SceneTruth t = scene.truth(f);
    const std::vector<cv::Point2d> centres{{t.cameras[a].x_px, t.cameras[a].y_px},
                                           {t.cameras[b].x_px, t.cameras[b].y_px}};
    const auto head = triangulate(cams, centres);
    ASSERT_TRUE(head);
    std::vector<cv::Mat> frames(2);
    scene.render(f, a, frames[0]);
    scene.render(f, b, frames[1]);
    ++tried;
    const Acquisition acq = acquireAutomatic(cams, frames, detector, {}, *head);
    if (!acq.ok) continue;
    ++ok;
    EXPECT_EQ(acq.views, 1);
    const cv::Vec3d forward(acq.pose.R(0, 1), acq.pose.R(1, 1), acq.pose.R(2, 1));
    const double ang =
        std::acos(std::clamp(forward.dot(t.facing), -1.0, 1.0)) * 180 / 3.14159265358979;
    std::printf("frame %ld: position %.3f m, forward %.1f deg\n", f,
                cv::norm(acq.pose.t - t.head_centre_m), ang);
    EXPECT_LT(cv::norm(acq.pose.t - t.head_centre_m), 0.05);
    EXPECT_LT(ang, 20.0);
  }
  std::printf("monocular acquisition: %d of %d frames\n", ok, tried);
  EXPECT_GE(ok, tried / 3);
  // Bad input: NaN head centre, a head centre far from the face.
  std::vector<cv::Mat> frames(2);
  scene.render(200, a, frames[0]);
  scene.render(200, b, frames[1]);
  FeaturePixels px = {};
  const SceneTruth t = scene.truth(200);
  std::copy(t.cameras[a].face_points_px.begin(), t.cameras[a].face_points_px.end(), px.begin());
  EXPECT_FALSE(acquireMonocular(cams, frames, 0, px, {std::nan(""), 0, 0}).ok);
  EXPECT_FALSE(acquireMonocular(cams, frames, 0, px, t.head_centre_m + cv::Vec3d(0, 0, 0.5)).ok);
  EXPECT_TRUE(acquireMonocular(cams, frames, 0, px, t.head_centre_m).ok);
}

// The monocular pitch: the lecturer looks up at the cameras (some 6 degrees) and nods. From
// the six true image points of a frontal view and the colour trackers' centre (exact, then
// 6 mm too high or too low, as the trackers give it: -13 +- 6 mm), the acquired head frame
// follows the true pitch; a level head would be off by the pitch itself.
TEST(Acquisition, MonocularPitchFollowsTheFace) {
  const RoomConfig room =
      loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  SyntheticScene scene(room, 1);
  const int a = scene.cameraIndex("cam2"), b = scene.cameraIndex("cam3");
  const std::vector<CameraModel> cams{scene.cameras()[a], scene.cameras()[b]};
  for (const double dz : {0.0, 0.006, -0.006}) {
    std::vector<double> err, level;
    for (std::int64_t f = 0; f < scene.frameCount(); f += 7) {
      const SceneTruth t = scene.truth(f);
      if (!(t.cameras[a].face_angle_deg < 25) || !t.cameras[a].face_visible) continue;
      const cv::Vec3d hint = colourCentreOf(t) + cv::Vec3d(0, 0, dz);
      FeaturePixels px;
      std::copy(t.cameras[a].face_points_px.begin(), t.cameras[a].face_points_px.end(), px.begin());
      std::vector<cv::Mat> frames(2);
      scene.render(f, a, frames[0]);
      scene.render(f, b, frames[1]);
      const Acquisition acq = acquireMonocular(cams, frames, 0, px, hint);
      ASSERT_TRUE(acq.ok) << "frame " << f << ": " << acq.error;
      err.push_back(std::abs(pitchDeg(acq) - t.head_pitch_deg));
      level.push_back(std::abs(t.head_pitch_deg));
    }
    std::printf(
        "hint %+.0f mm in height: %zu frames, median pitch error %.1f deg (level head: %.1f)\n",
        dz * 1000, err.size(), median(err), median(level));
    ASSERT_GE(err.size(), 10u);
    EXPECT_LT(median(err), dz == 0 ? 2.0 : 5.0);
    if (dz == 0) {
      EXPECT_LT(median(err), median(level) - 2.0);
    }
  }
}

// The eye bands' darkest blobs are often the brows (the synthetic classroom's faces, 15-20 px
// wide: a dark bar 1.5-2 px above the eye, the eye's own dark part its iris). Their ends
// stay the eye features (they track well); findFaceFeatures says how far below them the eyes
// lie, and the monocular acquisition reads the pitch there: with the brows taken for the
// eyes it read some 5 degrees high (server/headpose/README.md (17)). Frontal views of two
// seeds, the cascade's faces, the colour trackers' centre from the truth.
TEST(Acquisition, EyeRowBelowTheBrows) {
  const RoomConfig room =
      loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  UprightFaceDetector detector;
  std::vector<double> dy_features, dy_row, pitch_features, pitch_row;
  int brows = 0;
  for (std::uint64_t seed : {1, 2}) {
    SyntheticScene scene(room, seed);
    for (const char* id : {"cam1", "cam2", "cam3"}) {
      const int a = scene.cameraIndex(id), b = (a + 1) % 3;
      const std::vector<CameraModel> cams{scene.cameras()[a], scene.cameras()[b]};
      for (std::int64_t f = 0; f < scene.frameCount(); f += 10) {
        const SceneTruth t = scene.truth(f);
        if (!(t.cameras[a].face_angle_deg < 20) || !t.cameras[a].face_visible) continue;
        std::vector<cv::Mat> frames(2);
        scene.render(f, a, frames[0]);
        scene.render(f, b, frames[1]);
        const cv::Mat gray = toGray(frames[0]);
        const auto faces = detector.detectStandard(gray);
        if (faces.empty()) continue;
        const auto largest = std::max_element(faces.begin(), faces.end(),
                                              [](auto& x, auto& y) { return x.area() < y.area(); });
        const auto found = findFaceFeatures(gray, *largest);
        if (!found) continue;
        double dy = 0;
        for (int i = 0; i < kMouthLeft; ++i)
          dy += (found->px[i].y - t.cameras[a].face_points_px[static_cast<std::size_t>(i)].y) / 4;
        if (std::abs(dy) > 4) continue;  // another feature taken for an eye: not this test's
        brows += found->eye_row_offset_px > 0;
        dy_features.push_back(dy);
        dy_row.push_back(dy + found->eye_row_offset_px);
        const cv::Vec3d hint = colourCentreOf(t);
        for (const bool at_row : {false, true}) {
          const Acquisition acq = acquireMonocular(cams, frames, 0, found->px, hint, {},
                                                   at_row ? found->eye_row_offset_px : 0.0);
          if (!acq.ok) continue;
          (at_row ? pitch_row : pitch_features).push_back(pitchDeg(acq) - t.head_pitch_deg);
        }
      }
    }
  }
  std::printf(
      "%zu faces (%d with the brows found), medians: eye features %+.2f px from the true "
      "corners' row (+ = below), the eye row %+.2f; monocular pitch error %+.1f deg at the "
      "features, %+.1f at the eye row\n",
      dy_features.size(), brows, median(dy_features), median(dy_row), median(pitch_features),
      median(pitch_row));
  ASSERT_GE(dy_features.size(), 12u);
  EXPECT_GE(brows, static_cast<int>(dy_features.size()) / 3);
  EXPECT_LT(std::abs(median(dy_row)), std::abs(median(dy_features)));
  EXPECT_LT(std::abs(median(dy_row)), 1.0);
  ASSERT_GE(pitch_row.size(), 8u);
  EXPECT_LT(std::abs(median(pitch_row)), std::abs(median(pitch_features)));
}

// A face smaller than the cascade's window (cam1 sees the lecturer frontally across the room,
// an eye span of ~11 px, seed 1 frames 580-780): the whole frame has no detection, the
// enlarged square around the head centre has one. The eye and mouth cues at that size then
// succeed only now and then (one frame in eight here), so a tracker retries every frame.
TEST(Acquisition, SmallFaceFoundAroundTheHeadCentre) {
  const RoomConfig room =
      loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  SyntheticScene scene(room, 1);
  const int a = scene.cameraIndex("cam1"), b = scene.cameraIndex("cam3");
  const std::vector<CameraModel> cams{scene.cameras()[a], scene.cameras()[b]};
  UprightFaceDetector detector;
  int small = 0, detected = 0, acquired = 0;
  for (std::int64_t f = 600; f < 760; f += 20) {
    const SceneTruth t = scene.truth(f);
    std::vector<cv::Mat> frames(2);
    scene.render(f, a, frames[0]);
    scene.render(f, b, frames[1]);
    if (!detector.detectStandard(frames[0]).empty()) continue;  // not a small face after all
    ++small;
    // Without a head centre: no face in cam1, so no reason given for it.
    const Acquisition blind = acquireAutomatic(cams, frames, detector);
    EXPECT_FALSE(blind.ok);
    EXPECT_EQ(blind.error.find("cam1:"), std::string::npos) << blind.error;
    const std::vector<cv::Point2d> centres{{t.cameras[a].x_px, t.cameras[a].y_px},
                                           {t.cameras[b].x_px, t.cameras[b].y_px}};
    const auto head = triangulate(cams, centres);
    ASSERT_TRUE(head);
    const Acquisition acq = acquireAutomatic(cams, frames, detector, {}, *head);
    std::printf("frame %ld: eye span %.0f px: %s\n", f,
                cv::norm(t.cameras[a].face_points_px[3] - t.cameras[a].face_points_px[0]),
                acq.ok ? "acquired" : acq.error.c_str());
    // Found: acquired, or cam1's face had no cues, or its features went on to the model.
    detected += acq.ok || acq.error.find("cam1:") != std::string::npos ||
                acq.error.find("feature ") != std::string::npos;
    if (!acq.ok) continue;
    ++acquired;
    const cv::Vec3d forward(acq.pose.R(0, 1), acq.pose.R(1, 1), acq.pose.R(2, 1));
    const double ang =
        std::acos(std::clamp(forward.dot(t.facing), -1.0, 1.0)) * 180 / 3.14159265358979;
    std::printf("  position %.3f m, forward %.1f deg\n", cv::norm(acq.pose.t - t.head_centre_m),
                ang);
    EXPECT_LT(cv::norm(acq.pose.t - t.head_centre_m), 0.05);
    EXPECT_LT(ang, 25.0);
  }
  std::printf("small faces %d: detected %d, acquired %d\n", small, detected, acquired);
  EXPECT_GE(small, 4);
  EXPECT_EQ(detected, small);
  EXPECT_GE(acquired, 1);
}

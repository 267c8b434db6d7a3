#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"

using roomcast::CameraModel;
using roomcast::RoomConfig;
using roomcast::SceneTruth;
using roomcast::SyntheticScene;

namespace {

RoomConfig classroom() {
  return roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
}

// One scene and the ground truth of its whole loop, shared by the tests (building it is
// the slow part).
class SceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    room_ = new RoomConfig(classroom());
    scene_ = new SyntheticScene(*room_, 1);
    truths_ = new std::vector<SceneTruth>;
    for (std::int64_t f = 0; f < scene_->frameCount(); ++f) truths_->push_back(scene_->truth(f));
  }
  static void TearDownTestSuite() {
    delete truths_;
    delete scene_;
    delete room_;
  }
  static RoomConfig* room_;
  static SyntheticScene* scene_;
  static std::vector<SceneTruth>* truths_;
};
RoomConfig* SceneTest::room_ = nullptr;
SyntheticScene* SceneTest::scene_ = nullptr;
std::vector<SceneTruth>* SceneTest::truths_ = nullptr;

// Longest run of consecutive frames for which pred(frame truth) holds.
template <typename Pred>
int longestRun(const std::vector<SceneTruth>& truths, Pred pred) {
  int best = 0, run = 0;
  for (const auto& t : truths) {
    run = pred(t) ? run + 1 : 0;
    best = std::max(best, run);
  }
  return best;
}

cv::Vec3d meanInEllipse(const cv::Mat& img, const roomcast::CameraTruth& c, double shrink) {
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
  cv::ellipse(
      mask, cv::Point(cvRound(c.x_px), cvRound(c.y_px)),
      cv::Size(std::max(1, cvRound(c.hx_px * shrink)), std::max(1, cvRound(c.hy_px * shrink))), 0,
      0, 360, 255, -1);
  const cv::Scalar m = cv::mean(img, mask);
  return {m[0], m[1], m[2]};
}

}  // namespace

TEST_F(SceneTest, SameSeedSamePixelsOtherSeedOtherPixels) {
  SyntheticScene again(*room_, 1);
  SyntheticScene other(*room_, 2);
  for (std::int64_t frame : {0L, 137L, 401L}) {
    for (int c = 0; c < 3; ++c) {
      cv::Mat a, b, d;
      scene_->render(frame, c, a);
      again.render(frame, c, b);
      other.render(frame, c, d);
      ASSERT_EQ(a.type(), CV_8UC3);
      ASSERT_EQ(a.size(), cv::Size(640, 480));
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "frame " << frame << " camera " << c;
      cv::Mat diff;
      cv::absdiff(a, d, diff);
      EXPECT_GT(cv::countNonZero(diff.reshape(1)),
                static_cast<int>(a.total()))  // most bytes differ
          << "frame " << frame << " camera " << c;
    }
  }
  // Frames may be rendered in any order: the result does not depend on what came before.
  cv::Mat first, later;
  scene_->render(250, 1, first);
  scene_->render(12, 1, later);
  scene_->render(250, 1, later);
  EXPECT_EQ(cv::norm(first, later, cv::NORM_INF), 0);
}

TEST_F(SceneTest, TruthAgreesWithTheCameraModels) {
  const auto& cams = scene_->cameras();
  ASSERT_EQ(cams.size(), 3u);
  EXPECT_EQ(scene_->frameCount(), 600);
  EXPECT_EQ(scene_->cameraIndex("cam2"), 1);
  EXPECT_EQ(scene_->cameraIndex("nope"), -1);
  for (const auto& t : *truths_) {
    ASSERT_EQ(t.cameras.size(), 3u);
    EXPECT_NEAR(cv::norm(t.facing), 1.0, 1e-9);
    EXPECT_NEAR(std::atan2(t.facing[1], t.facing[0]) * 180 / CV_PI, t.head_yaw_deg, 1e-6);
    EXPECT_NEAR(std::asin(t.facing[2]) * 180 / CV_PI, t.head_pitch_deg, 1e-6);
    ASSERT_EQ(t.face_points_m.size(), 6u);
    // Feature points lie on the front of the head, the eyes above the mouth.
    for (const auto& p : t.face_points_m) {
      EXPECT_LT(cv::norm(p - t.head_centre_m), 0.12);
      EXPECT_GT((p - t.head_centre_m).dot(t.facing), 0.03);
    }
    EXPECT_GT(t.face_points_m[0][2], t.face_points_m[4][2]);
    for (std::size_t c = 0; c < 3; ++c) {
      const auto& ct = t.cameras[c];
      EXPECT_EQ(ct.camera_id, cams[c].id);
      const auto centre = cams[c].project(t.head_centre_m);
      ASSERT_TRUE(centre.has_value());
      // The silhouette's centre is the projected 3-D centre, up to perspective.
      EXPECT_NEAR(ct.x_px, centre->x, 0.1 * ct.hx_px + 0.5);
      EXPECT_NEAR(ct.y_px, centre->y, 0.1 * ct.hy_px + 0.5);
      // Half axes match the head's size at its distance (0.078..0.115 m half extents).
      const double depth = (cams[c].R * t.head_centre_m + cams[c].t)[2];
      const double f = cams[c].K(0, 0);
      EXPECT_GT(ct.hx_px, 0.07 * f / depth);
      EXPECT_LT(ct.hx_px, 0.125 * f / depth);
      EXPECT_GT(ct.hy_px, 0.07 * f / depth);
      EXPECT_LT(ct.hy_px, 0.125 * f / depth);
      ASSERT_EQ(ct.face_points_px.size(), 6u);
      for (std::size_t i = 0; i < 6; ++i) {
        const auto p = cams[c].project(t.face_points_m[i]);
        ASSERT_TRUE(p.has_value());
        EXPECT_NEAR(ct.face_points_px[i].x, p->x, 1e-9);
        EXPECT_NEAR(ct.face_points_px[i].y, p->y, 1e-9);
      }
      EXPECT_GE(ct.visible_fraction, 0.0);
      EXPECT_LE(ct.visible_fraction, 1.0);
      const cv::Vec3d to_cam = cv::normalize(cams[c].centre() - t.head_centre_m);
      EXPECT_NEAR(std::acos(to_cam.dot(t.facing)) * 180 / CV_PI, ct.face_angle_deg, 1e-6);
    }
  }
}

TEST_F(SceneTest, FaceVisibilityAndMostFrontalAreConsistent) {
  for (const auto& t : *truths_) {
    double best = 1e9;
    std::string best_id;
    for (const auto& ct : t.cameras) {
      EXPECT_EQ(ct.face_visible, ct.face_angle_deg < 75.0 && ct.visible_fraction >= 0.5)
          << "frame " << t.frame << " " << ct.camera_id;
      if (ct.face_visible && ct.face_angle_deg < best) {
        best = ct.face_angle_deg;
        best_id = ct.camera_id;
      }
    }
    EXPECT_EQ(t.most_frontal_camera, best_id) << "frame " << t.frame;
  }
  // Each camera is the most frontal one for several seconds in a row, so a director with a
  // 2 s minimum shot can follow; and for a while no camera sees the face.
  for (const auto& cam : scene_->cameras()) {
    const int run =
        longestRun(*truths_, [&](const SceneTruth& t) { return t.most_frontal_camera == cam.id; });
    EXPECT_GE(run, 75) << cam.id;  // 2.5 s at 30 fps
  }
  EXPECT_GE(longestRun(*truths_, [](const SceneTruth& t) { return t.most_frontal_camera.empty(); }),
            30);
}

TEST_F(SceneTest, PillarHidesTheHeadFromOneCameraForAWhile) {
  const auto& cams = scene_->cameras();
  RoomConfig open_room = *room_;
  open_room.scene.occluder = false;
  SyntheticScene open_scene(open_room, 1);
  bool found = false;
  for (std::size_t c = 0; c < cams.size(); ++c) {
    // Hidden: nothing of the head visible although it is in front of the camera and its
    // ellipse lies inside the image.
    auto hidden = [&](const SceneTruth& t) {
      const auto& ct = t.cameras[c];
      return ct.visible_fraction == 0.0 && ct.x_px - ct.hx_px > 0 && ct.x_px + ct.hx_px < 640 &&
             ct.y_px - ct.hy_px > 0 && ct.y_px + ct.hy_px < 480;
    };
    const int run = longestRun(*truths_, hidden);
    if (run < 30) continue;  // at least 1 s
    EXPECT_LE(run, 90) << "hidden for more than 3 s";
    found = true;
    // It is the pillar: without it the same frames see the whole head.
    for (const auto& t : *truths_) {
      if (!hidden(t)) continue;
      EXPECT_GT(open_scene.truth(t.frame).cameras[c].visible_fraction, 0.95);
      break;
    }
  }
  EXPECT_TRUE(found) << "no camera loses the head behind the pillar for 1 s";
  // Unoccluded heads inside the image are fully visible.
  for (const auto& t : *truths_) {
    for (const auto& ct : open_scene.truth(t.frame).cameras) {
      if (ct.x_px - ct.hx_px > 0 && ct.x_px + ct.hx_px < 640 && ct.y_px - ct.hy_px > 0 &&
          ct.y_px + ct.hy_px < 480) {
        ASSERT_GT(ct.visible_fraction, 0.9) << "frame " << t.frame << " " << ct.camera_id;
      }
    }
  }
}

TEST_F(SceneTest, PixelsShowWhatTheTruthSays) {
  RoomConfig quiet = *room_;
  quiet.scene.noise_sigma = 0;
  SyntheticScene scene(quiet, 1);
  int checked_faces = 0, checked_hidden = 0;
  for (const auto& t : *truths_) {
    if (t.frame % 10) continue;
    for (std::size_t c = 0; c < 3; ++c) {
      const auto& ct = t.cameras[c];
      cv::Mat img;
      if (ct.face_visible && ct.face_angle_deg < 20 && ct.visible_fraction > 0.99) {
        scene.render(t.frame, static_cast<int>(c), img);
        // The middle of a frontal head is skin: red over green over blue.
        const cv::Vec3d m = meanInEllipse(img, ct, 0.4);
        EXPECT_GT(m[2], m[1]) << "frame " << t.frame << " camera " << c;
        EXPECT_GT(m[1], m[0]) << "frame " << t.frame << " camera " << c;
        EXPECT_GT(m[2], 110) << "frame " << t.frame << " camera " << c;
        ++checked_faces;
      } else if (ct.visible_fraction == 0 && ct.x_px > 0 && ct.x_px < 640 && ct.y_px > 0 &&
                 ct.y_px < 480) {
        scene.render(t.frame, static_cast<int>(c), img);
        // Behind the pillar: grey concrete, no skin or hair.
        const cv::Vec3d m = meanInEllipse(img, ct, 0.8);
        EXPECT_LT(std::abs(m[2] - m[0]), 15) << "frame " << t.frame << " camera " << c;
        EXPECT_GT(m[1], 60) << "frame " << t.frame << " camera " << c;
        ++checked_hidden;
      }
    }
  }
  EXPECT_GT(checked_faces, 20);
  EXPECT_GT(checked_hidden, 2);
}

TEST(SyntheticScene, ColourGainAndSensorNoise) {
  RoomConfig room = classroom();
  room.scene.noise_sigma = 0;
  room.cameras.resize(2);
  room.cameras[1].pose = room.cameras[0].pose;
  room.cameras[0].color_gain = {1, 1, 1};
  room.cameras[1].color_gain = {0.8, 1.0, 1.15};
  SyntheticScene scene(room, 3);
  cv::Mat a, b;
  scene.render(40, 0, a);
  scene.render(40, 1, b);
  // Compare pixels that do not saturate.
  cv::Mat mask;
  cv::inRange(a, cv::Scalar(10, 10, 10), cv::Scalar(200, 200, 200), mask);
  const cv::Scalar ma = cv::mean(a, mask), mb = cv::mean(b, mask);
  EXPECT_NEAR(mb[0] / ma[0], 0.8, 0.01);
  EXPECT_NEAR(mb[1] / ma[1], 1.0, 0.01);
  EXPECT_NEAR(mb[2] / ma[2], 1.15, 0.015);

  room.scene.noise_sigma = 3;
  SyntheticScene noisy(room, 3);
  cv::Mat n;
  noisy.render(40, 0, n);
  cv::Mat diff;
  cv::subtract(n, a, diff, mask, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(mean[0], 0, 0.1);
  EXPECT_NEAR(stddev[0], 3.0, 0.3);
}

TEST(SyntheticScene, FaceIsDetectedByHaarCascadeAtCloseRange) {
  const std::string cascade_file =
      "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
  if (!std::filesystem::exists(cascade_file)) GTEST_SKIP() << cascade_file << " not installed";
  cv::CascadeClassifier cascade(cascade_file);
  ASSERT_FALSE(cascade.empty());
  // A camera 1.5 m in front of the lecturer's first position, which the lecturer looks at.
  RoomConfig room = classroom();
  room.scene.occluder = false;
  room.cameras.resize(1);
  room.cameras[0].pose->position_m = {2.6, 2.9, 1.75};
  room.cameras[0].pose->look_at_m = {2.0, 1.5, 1.63};
  room.cameras[0].pose->hfov_deg = 50;
  SyntheticScene scene(room, 1);
  const SceneTruth t = scene.truth(0);
  ASSERT_TRUE(t.cameras[0].face_visible);
  cv::Mat img, gray;
  scene.render(0, 0, img);
  cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  std::vector<cv::Rect> faces;
  cascade.detectMultiScale(gray, faces, 1.1, 3, 0, {20, 20});
  ASSERT_EQ(faces.size(), 1u);
  const cv::Point2d centre(faces[0].x + 0.5 * faces[0].width, faces[0].y + 0.5 * faces[0].height);
  EXPECT_NEAR(centre.x, t.cameras[0].x_px, 0.5 * t.cameras[0].hx_px);
  EXPECT_NEAR(centre.y, t.cameras[0].y_px, 0.6 * t.cameras[0].hy_px);
}

TEST(SyntheticScene, CalibrationFilesRoundTrip) {
  SyntheticScene scene(classroom(), 1);
  const auto dir = std::filesystem::temp_directory_path() / "roomcast_scene_calib";
  std::filesystem::create_directories(dir);
  for (const CameraModel& cam : scene.cameras()) {
    const std::string path = (dir / (cam.id + ".yml")).string();
    roomcast::saveCamera(cam, path);
    const CameraModel back = roomcast::loadCamera(path, cam.id);
    EXPECT_EQ(back.image_size, cam.image_size);
    EXPECT_LT(cv::norm(cv::Mat(back.K), cv::Mat(cam.K), cv::NORM_INF), 1e-9);
    EXPECT_LT(cv::norm(cv::Mat(back.R), cv::Mat(cam.R), cv::NORM_INF), 1e-9);
    EXPECT_LT(cv::norm(back.t - cam.t), 1e-9);
    const auto p = cam.project({3.0, 1.5, 1.6}), q = back.project({3.0, 1.5, 1.6});
    ASSERT_TRUE(p && q);
    EXPECT_LT(cv::norm(*p - *q), 1e-6);
  }
  std::filesystem::remove_all(dir);
}

TEST(SyntheticScene, TruthJsonRoundTrip) {
  SyntheticScene scene(classroom(), 1);
  const SceneTruth t = scene.truth(77);
  const std::string line = roomcast::truthToJson(t);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  for (const char* key :
       {"\"frame\"", "\"time_s\"", "\"head_centre_m\"", "\"facing\"", "\"head_yaw_deg\"",
        "\"head_pitch_deg\"", "\"face_points_m\"", "\"most_frontal_camera\"", "\"cameras\"",
        "\"x_px\"", "\"hx_px\"", "\"visible_fraction\"", "\"face_visible\"", "\"face_angle_deg\"",
        "\"face_points_px\""})
    EXPECT_NE(line.find(key), std::string::npos) << key;
  const SceneTruth back = roomcast::truthFromJson(line);
  EXPECT_EQ(back.frame, 77);
  EXPECT_NEAR(back.time_s, t.time_s, 1e-12);
  EXPECT_LT(cv::norm(back.head_centre_m - t.head_centre_m), 1e-12);
  EXPECT_EQ(back.most_frontal_camera, t.most_frontal_camera);
  ASSERT_EQ(back.cameras.size(), t.cameras.size());
  for (std::size_t c = 0; c < t.cameras.size(); ++c) {
    EXPECT_EQ(back.cameras[c].camera_id, t.cameras[c].camera_id);
    EXPECT_NEAR(back.cameras[c].hx_px, t.cameras[c].hx_px, 1e-9);
    EXPECT_EQ(back.cameras[c].face_visible, t.cameras[c].face_visible);
    ASSERT_EQ(back.cameras[c].face_points_px.size(), 6u);
    EXPECT_NEAR(back.cameras[c].face_points_px[5].y, t.cameras[c].face_points_px[5].y, 1e-9);
  }
}

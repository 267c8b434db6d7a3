// The hard classroom's scene features (config/classroom-hard.yaml, scene: keys), each seen in
// the rendered pixels or the truth: textures, clutter, per-camera exposure, JPEG, motion
// blur, the look-alike who crosses, the path out of views, perturbed extrinsics, clock
// offsets, determinism. Small images keep it fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"

using roomcast::RoomConfig;
using roomcast::SceneTruth;
using roomcast::SyntheticScene;

namespace {

constexpr const char* kHardRoom = ROOMCAST_SOURCE_DIR "/config/classroom-hard.yaml";
constexpr const char* kTextures = "/usr/share/doc/opencv-doc/examples/data/building.jpg";

bool texturesInstalled() {
  return std::filesystem::exists(kTextures);
}

// The easy classroom at 160 x 120 without noise: the base every feature is switched on over.
RoomConfig easySmall() {
  RoomConfig room = roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  room.scene.width_px = 160;
  room.scene.height_px = 120;
  room.scene.noise_sigma = 0;
  return room;
}

// Fraction of pixels that differ between two images.
double changed(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff, grey;
  cv::absdiff(a, b, diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  return static_cast<double>(cv::countNonZero(grey > 0)) / static_cast<double>(grey.total());
}

cv::Mat frameOf(const RoomConfig& room, std::uint64_t seed, std::int64_t frame, int camera) {
  const SyntheticScene scene(room, seed);
  cv::Mat out;
  scene.render(frame, camera, out);
  return out;
}

}  // namespace

TEST(SceneHard, PhotographTexturesShowOnWallsAndFloor) {
  if (!texturesInstalled()) GTEST_SKIP() << kTextures << " not installed (opencv-doc)";
  const RoomConfig easy = easySmall();
  RoomConfig textured = easy;
  textured.scene.wall_texture = kTextures;
  const cv::Mat a = frameOf(easy, 1, 0, 0), b = frameOf(textured, 1, 0, 0);
  EXPECT_GT(changed(a, b), 0.3);  // the walls fill much of the view
  // The photograph brings edges the plaster does not have.
  auto edges = [](const cv::Mat& img) {
    cv::Mat grey, lap;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    cv::Laplacian(grey, lap, CV_32F);
    cv::Scalar mean, sd;
    cv::meanStdDev(lap, mean, sd);
    return sd[0];
  };
  EXPECT_GT(edges(b), 1.5 * edges(a));
  textured.scene.floor_texture = "/usr/share/doc/opencv-doc/examples/data/stuff.jpg";
  if (std::filesystem::exists(textured.scene.floor_texture)) {
    EXPECT_GT(changed(b, frameOf(textured, 1, 0, 0)), 0.05);
  }
}

TEST(SceneHard, DarkClutterAddsHairColouredPixels) {
  const RoomConfig easy = easySmall();
  RoomConfig cluttered = easy;
  cluttered.scene.chairs = 14;
  cluttered.scene.monitors = 6;
  cluttered.scene.bags = 6;
  auto dark = [](const cv::Mat& img) {
    cv::Mat mask;
    cv::inRange(img, cv::Scalar(0, 0, 0), cv::Scalar(80, 80, 100), mask);
    return cv::countNonZero(mask);
  };
  int more = 0;
  for (int c = 0; c < 3; ++c) {
    const cv::Mat a = frameOf(easy, 2, 0, c), b = frameOf(cluttered, 2, 0, c);
    if (dark(b) > dark(a) + 20) ++more;
  }
  EXPECT_GE(more, 2);  // most cameras see some of it
}

TEST(SceneHard, ExposureAndWhiteBalanceDifferPerCameraAndFollowTheSeed) {
  RoomConfig room = easySmall();
  room.cameras.resize(3);
  for (auto& c : room.cameras) {
    c.pose = room.cameras[0].pose;  // three cameras in one place: only their gains differ
    c.color_gain = {1, 1, 1};
  }
  cv::Mat plain0 = frameOf(room, 5, 10, 0), plain1 = frameOf(room, 5, 10, 1);
  EXPECT_EQ(changed(plain0, plain1), 0.0);
  room.scene.exposure_range_stops = 0.5;
  room.scene.white_balance_range = 0.12;
  const SyntheticScene scene(room, 5);
  std::vector<cv::Scalar> means;
  cv::Mat mask;
  cv::inRange(plain0, cv::Scalar(15, 15, 15), cv::Scalar(150, 150, 150), mask);  // no clipping
  for (int c = 0; c < 3; ++c) {
    cv::Mat img;
    scene.render(10, c, img);
    means.push_back(cv::mean(img, mask));
  }
  const cv::Scalar base = cv::mean(plain0, mask);
  double spread = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) {
      const double gain = means[static_cast<std::size_t>(c)][k] / base[k];
      EXPECT_GT(gain, std::exp2(-0.5) * 0.88 - 0.02);
      EXPECT_LT(gain, std::exp2(0.5) * 1.12 + 0.02);
      spread = std::max(spread, std::abs(gain - 1));
    }
  EXPECT_GT(spread, 0.05);
  // Each camera's colour balance differs from the others' (not one gain for all).
  auto balance = [&](std::size_t c) { return means[c][2] / means[c][0]; };
  EXPECT_GT(std::max({std::abs(balance(0) - balance(1)), std::abs(balance(1) - balance(2)),
                      std::abs(balance(0) - balance(2))}),
            0.02);
  // Another seed, other gains.
  const SyntheticScene other(room, 6);
  cv::Mat a, b;
  scene.render(10, 0, a);
  other.render(10, 0, b);
  EXPECT_GT(changed(a, b), 0.3);
}

TEST(SceneHard, JpegAndMotionBlurChangePixels) {
  RoomConfig room = easySmall();
  const cv::Mat plain = frameOf(room, 1, 60, 1);  // the lecturer walks at frame 60 (2 s)
  room.scene.jpeg_quality = 50;
  const cv::Mat jpeg = frameOf(room, 1, 60, 1);
  EXPECT_GT(changed(plain, jpeg), 0.3);
  cv::Mat diff;
  cv::absdiff(plain, jpeg, diff);
  EXPECT_LT(cv::mean(diff)[0], 8.0);  // artefacts, not another picture
  room.scene.jpeg_quality = 0;
  room.scene.motion_blur_s = 0.03;
  const cv::Mat blurred = frameOf(room, 1, 60, 1);
  const double moved = changed(plain, blurred);
  EXPECT_GT(moved, 0.0005);
  EXPECT_LT(moved, 0.2);  // only where people move; the room stays sharp
  // Standing still (path time 7 s: the lecturer holds at x = 3.6 m) nothing of the room blurs.
  room.scene.distractor = false;
  const cv::Mat still_blur = frameOf(room, 1, 225, 0);
  room.scene.motion_blur_s = 0;
  EXPECT_LT(changed(frameOf(room, 1, 225, 0), still_blur), 0.01);
}

TEST(SceneHard, PerturbedExtrinsicsMoveTheImageButNotTheCalibration) {
  RoomConfig room = easySmall();
  room.scene.width_px = 640;  // pixels at the real scale
  room.scene.height_px = 480;
  room.scene.extrinsic_error_m = 0.03;
  room.scene.extrinsic_error_deg = 0.5;
  const SyntheticScene scene(room, 3);
  const SyntheticScene exact(easySmall(), 3);
  const cv::Vec3d head(4.0, 1.5, 1.6);
  for (std::size_t c = 0; c < scene.cameras().size(); ++c) {
    const roomcast::CameraModel nominal = roomcast::cameraModel(room, room.cameras[c]);
    EXPECT_LT(cv::norm(scene.cameras()[c].R - nominal.R), 1e-12);  // the calibration stays
    EXPECT_LT(cv::norm(scene.cameras()[c].t - nominal.t), 1e-12);
    const auto& rendered = scene.renderedCameras()[c];
    EXPECT_NEAR(cv::norm(rendered.centre() - nominal.centre()), 0.03, 1e-9);
    const auto p = nominal.project(head), q = rendered.project(head);
    ASSERT_TRUE(p && q);
    const double px = std::hypot(p->x - q->x, p->y - q->y);
    EXPECT_GT(px, 1.0) << nominal.id;  // 0.5 deg is ~5 px at 640 px wide
    EXPECT_LT(px, 20.0) << nominal.id;
  }
  // The truth is what the image shows: the rendered cameras' projection.
  const SceneTruth t = scene.truth(0);
  for (std::size_t c = 0; c < t.cameras.size(); ++c) {
    const auto q = scene.renderedCameras()[c].project(t.head_centre_m);
    ASSERT_TRUE(q);
    EXPECT_NEAR(t.cameras[c].x_px, q->x, 3.0);
    EXPECT_NEAR(t.cameras[c].y_px, q->y, 3.0);
  }
}

TEST(SceneHard, ClockOffsetsShiftWhatEachCameraCaptures) {
  RoomConfig room = easySmall();
  room.scene.distractor = false;
  RoomConfig offset = room;
  offset.scene.clock_offset_frames = 1.0;
  const SyntheticScene synced(room, 4), shifted(offset, 4);
  std::vector<double> offsets;
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(synced.clockOffsetS(c), 0.0);
    const double o = shifted.clockOffsetS(c);
    EXPECT_LE(std::abs(o), 1.0 / room.scene.fps + 1e-12);
    offsets.push_back(o);
  }
  EXPECT_NE(offsets[0], offsets[1]);
  // Frame 60: the lecturer walks along x. A camera's truth lies between the synced truths of
  // the neighbouring frames its offset falls between; the 3-D truth stays the frame's own.
  const std::int64_t k = 60;
  const SceneTruth s = shifted.truth(k), a = synced.truth(k);
  EXPECT_EQ(s.head_centre_m, a.head_centre_m);
  int moved = 0;
  for (int c = 0; c < 3; ++c) {
    const auto cs = static_cast<std::size_t>(c);
    const double o = offsets[cs] * room.scene.fps;  // frames
    const SceneTruth lo = synced.truth(k + static_cast<std::int64_t>(std::floor(o)));
    const SceneTruth hi = synced.truth(k + static_cast<std::int64_t>(std::ceil(o)));
    const double x = s.cameras[cs].x_px;
    EXPECT_GE(x, std::min(lo.cameras[cs].x_px, hi.cameras[cs].x_px) - 0.05);
    EXPECT_LE(x, std::max(lo.cameras[cs].x_px, hi.cameras[cs].x_px) + 0.05);
    if (std::abs(x - a.cameras[cs].x_px) > 0.1) ++moved;
  }
  EXPECT_GE(moved, 2);
  // And the pixels are of that moment.
  cv::Mat img_s, img_a;
  shifted.render(k, 0, img_s);
  synced.render(k, 0, img_a);
  EXPECT_GT(changed(img_s, img_a), 0.0);
}

TEST(SceneHard, LookAlikeCrossesInFrontAndTheLecturerLeavesViews) {
  RoomConfig room = easySmall();
  room.scene.fps = 10;
  room.scene.occluder = false;  // only people hide the head
  room.scene.distractor_look = "lecturer";
  room.scene.distractor_path = "crossing";
  room.scene.lecturer_path = "corners";
  const SyntheticScene scene(room, 11);
  const int n = static_cast<int>(scene.frameCount());
  std::vector<int> hidden(3, 0), out(3, 0), back(3, 0);
  std::vector<bool> was_out(3, false);
  for (int f = 0; f < n; ++f) {
    const SceneTruth t = scene.truth(f);
    for (std::size_t c = 0; c < 3; ++c) {
      const auto& ct = t.cameras[c];
      const bool in_image = ct.x_px >= 0 && ct.y_px >= 0 && ct.x_px < room.scene.width_px &&
                            ct.y_px < room.scene.height_px;
      if (in_image && ct.visible_fraction < 0.5 && ct.x_px - ct.hx_px > 0 &&
          ct.x_px + ct.hx_px < room.scene.width_px)
        ++hidden[c];  // inside the image but hidden: by the other person
      if (ct.visible_fraction == 0 && !in_image) {
        ++out[c];
        was_out[c] = true;
      } else if (was_out[c] && ct.visible_fraction > 0.9) {
        ++back[c];
        was_out[c] = false;
      }
    }
  }
  EXPECT_GT(*std::max_element(hidden.begin(), hidden.end()), 0);
  int leaves_and_returns = 0;
  for (std::size_t c = 0; c < 3; ++c)
    if (out[c] >= 5 && back[c] >= 1) ++leaves_and_returns;
  EXPECT_GE(leaves_and_returns, 2);
}

TEST(SceneHard, HardRoomIsDeterministicPerSeed) {
  if (!texturesInstalled()) GTEST_SKIP() << kTextures << " not installed (opencv-doc)";
  RoomConfig room = roomcast::loadRoomConfig(kHardRoom);
  room.scene.width_px = 160;
  room.scene.height_px = 120;
  const cv::Mat a = frameOf(room, 12, 33, 3), b = frameOf(room, 12, 33, 3);
  EXPECT_EQ(changed(a, b), 0.0);
  EXPECT_EQ(roomcast::truthToJson(SyntheticScene(room, 12).truth(33)),
            roomcast::truthToJson(SyntheticScene(room, 12).truth(33)));
  EXPECT_GT(changed(a, frameOf(room, 13, 33, 3)), 0.3);
}

// The hand labels of caliscope's charuco_calibration and post_optimization sessions
// (tests/eval/labels) are what their README says: every frame of the four 1280x720 views,
// heads inside the image (or their top just above it) with plausible ellipses, motion a seated
// man's head makes in 1/6 s, `others` on every frame and empty (nobody else is in the room;
// the cat is not labelled), the head hidden only where the README says, and the labels at key
// frames equal the hand readings in the keys file. With a clone of mprib/caliscope named by
// ROOMCAST_CALISCOPE_DIR, also the sizes and frame counts of its videos.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCameras[] = {"cam_0", "cam_1", "cam_2", "cam_3"};

struct Clip {
  const char* name;     // label file tests/eval/labels/<name>.json, keys keys_<name>.json
  const char* session;  // caliscope's tests/sessions/<session>
  int frames;
  int hidden[4];  // frames without the head per camera (README: cam_0 0-15, cam_1 39-43)
};
constexpr Clip kCharuco{"caliscope_charuco_calibration", "charuco_calibration", 111, {0, 0, 0, 0}};
constexpr Clip kPostOpt{"caliscope_post_optimization", "post_optimization", 57, {16, 5, 0, 0}};

json load(const std::string& name) {
  const fs::path path = fs::path(ROOMCAST_SOURCE_DIR) / "tests/eval/labels" / name;
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot open " << path;
    return json::object();
  }
  return json::parse(in);
}

void checkClip(const Clip& clip) {
  const int kFrames = clip.frames;
  const json labels = load(std::string(clip.name) + ".json");
  ASSERT_TRUE(labels.contains("cameras"));
  EXPECT_EQ(labels.at("clip").get<std::string>(), clip.name);
  EXPECT_EQ(labels.at("fps").get<int>(), 6);
  ASSERT_EQ(labels.at("cameras").size(), 4u);
  for (int ci = 0; ci < 4; ++ci) {
    const char* cam = kCameras[ci];
    const json& c = labels.at("cameras").at(cam);
    int hidden = 0;
    EXPECT_EQ(c.at("width").get<int>(), 1280) << cam;
    EXPECT_EQ(c.at("height").get<int>(), 720) << cam;
    const json& frames = c.at("frames");
    ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames)) << cam;
    for (int f = 0; f < kFrames; ++f) {
      const json& e = frames.at(f);
      const std::string where = std::string(cam) + " frame " + std::to_string(f);
      EXPECT_EQ(e.at("frame").get<int>(), f) << where;
      ASSERT_TRUE(e.contains("others")) << where;
      EXPECT_TRUE(e.at("others").empty()) << where << ": nobody else is in the room";
      if (!e.at("visible").get<bool>()) {
        ++hidden;
        EXPECT_FALSE(e.contains("x") || e.contains("y")) << where << ": hidden with a position";
        continue;
      }
      const double x = e.at("x").get<double>(), y = e.at("y").get<double>();
      const double hx = e.at("hx").get<double>(), hy = e.at("hy").get<double>();
      EXPECT_TRUE(x >= 0 && x < 1280 && y >= 0 && y < 720) << where << ": centre outside";
      // A close-up: heads 100-190 px across; in cam_0 the crown is up to ~30 px above the top
      // (charuco_calibration) or 65 px when the head comes in from the top (post_optimization 16).
      EXPECT_TRUE(hx >= 50 && hx <= 110 && hy >= hx && hy <= 1.6 * hx)
          << where << ": half axes " << hx << ", " << hy;
      EXPECT_GE(y - hy, -70) << where << ": head far above the image";
      if (f > 0 && frames.at(f - 1).at("visible").get<bool>()) {
        // Seated and gesturing, the head moves at most ~0.35 of its half width in 1/6 s; a
        // larger step is a slip (a key on the wrong frame, the template following a hand).
        const json& p = frames.at(f - 1);
        const double step = std::hypot(x - p.at("x").get<double>(), y - p.at("y").get<double>());
        EXPECT_LE(step, 0.5 * p.at("hx").get<double>()) << where << ": the head jumps " << step;
      }
    }
    EXPECT_EQ(hidden, clip.hidden[ci]) << cam << ": frames without the head";
  }
}

TEST(CaliscopeLabels, CharucoCalibrationClipIsComplete) {
  checkClip(kCharuco);
}

TEST(CaliscopeLabels, PostOptimizationClipIsComplete) {
  checkClip(kPostOpt);
}

TEST(CaliscopeLabels, KeyFramesAreTheHandReadings) {
  for (const Clip& clip : {kCharuco, kPostOpt}) {
    const json labels = load(std::string(clip.name) + ".json");
    const json keys = load("keys_" + std::string(clip.name) + ".json");
    ASSERT_TRUE(labels.contains("cameras") && keys.contains("target"));
    for (const char* cam : kCameras) {
      const json& views = keys.at("target").at("views").at(cam);
      // Keys at least every 10th frame on average.
      EXPECT_GE(views.size(), static_cast<size_t>((clip.frames - 1) / 10 + 1)) << cam;
      for (const auto& [frame, v] : views.items()) {
        const json& e = labels.at("cameras").at(cam).at("frames").at(std::stoi(frame));
        const std::string where = std::string(cam) + " key " + frame;
        EXPECT_NEAR(e.at("x").get<double>(), v.at(0).get<double>(), 0.051) << where;
        EXPECT_NEAR(e.at("y").get<double>(), v.at(1).get<double>(), 0.051) << where;
        EXPECT_NEAR(e.at("hx").get<double>(), v.at(2).get<double>(), 0.051) << where;
        EXPECT_NEAR(e.at("hy").get<double>(), v.at(3).get<double>(), 0.051) << where;
      }
    }
  }
}

TEST(CaliscopeLabels, SizesMatchTheVideos) {
  const char* dir = std::getenv("ROOMCAST_CALISCOPE_DIR");
  const fs::path sessions = fs::path(dir ? dir : "") / "tests/sessions";
  if (!dir || !fs::exists(sessions / kCharuco.session / "calibration/extrinsic/cam_0.mp4")) {
    GTEST_SKIP() << "set ROOMCAST_CALISCOPE_DIR to a clone of mprib/caliscope to check the videos";
  }
  for (const Clip& clip : {kCharuco, kPostOpt}) {
    const fs::path videos = sessions / clip.session / "calibration/extrinsic";
    const json labels = load(std::string(clip.name) + ".json");
    ASSERT_TRUE(labels.contains("cameras"));
    for (const char* cam : kCameras) {
      const fs::path video = videos / (std::string(cam) + ".mp4");
      cv::VideoCapture cap(video.string());
      ASSERT_TRUE(cap.isOpened()) << video;
      const json& c = labels.at("cameras").at(cam);
      EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)), c.at("width").get<int>())
          << video;
      EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT)), c.at("height").get<int>())
          << video;
      int n = 0;
      for (cv::Mat im; cap.read(im);) ++n;  // 57-111 small frames: decode them all
      EXPECT_EQ(n, clip.frames) << video;
    }
  }
}

}  // namespace

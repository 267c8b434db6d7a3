// The hand labels of the real Pose2Sim clips (tests/eval/labels) are what their README says:
// every frame of every camera, heads inside the image with plausible ellipses, motion that a
// head can make in 1/60 s, "others" only in the multi-person file; and, when the clips are
// present (shared/data/multicam, not part of the project), sizes that match the videos.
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

constexpr int kFrames = 100;
constexpr const char* kCameras[] = {"cam01", "cam02", "cam03", "cam04"};
constexpr const char* kSingle = "pose2sim_demo_singleperson";
constexpr const char* kMulti = "pose2sim_demo_multiperson";

json loadLabels(const std::string& clip) {
  const fs::path path = fs::path(ROOMCAST_SOURCE_DIR) / "tests/eval/labels" / (clip + ".json");
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot open " << path;
    return json::object();
  }
  return json::parse(in);
}

fs::path sharedDir() {
  if (const char* env = std::getenv("ROOMCAST_SHARED_DIR")) {
    return env;
  }
  return fs::path(ROOMCAST_SOURCE_DIR) / ".." / "shared";
}

void expectHead(const json& h, int width, int height, const std::string& where) {
  const double x = h.at("x").get<double>();
  const double y = h.at("y").get<double>();
  const double hx = h.at("hx").get<double>();
  const double hy = h.at("hy").get<double>();
  EXPECT_TRUE(x >= 0 && x < width && y >= 0 && y < height) << where << ": centre outside the image";
  // Heads in these 1920-pixel-high portrait views are 60-160 px across.
  EXPECT_TRUE(hx >= 10 && hx <= 200 && hy >= 10 && hy <= 200)
      << where << ": half axes " << hx << ", " << hy;
  EXPECT_TRUE(hy >= 0.8 * hx && hy <= 2.5 * hx)
      << where << ": not a head's shape (" << hx << " x " << hy << ")";
}

// A head does not move half its own width between two frames at 60 fps; a larger step is a
// labelling slip (a key frame on the wrong person, a colour blob merging with the background).
void expectSmallStep(const json& a, const json& b, const std::string& where) {
  const double step = std::hypot(a.at("x").get<double>() - b.at("x").get<double>(),
                                 a.at("y").get<double>() - b.at("y").get<double>());
  EXPECT_LE(step, 0.5 * a.at("hx").get<double>()) << where << ": the head jumps " << step << " px";
}

void checkClip(const std::string& clip, bool withOthers) {
  const json labels = loadLabels(clip);
  ASSERT_TRUE(labels.contains("cameras")) << clip;
  EXPECT_EQ(labels.at("clip").get<std::string>(), clip);
  EXPECT_EQ(labels.at("fps").get<int>(), 60);
  EXPECT_FALSE(labels.at("target").get<std::string>().empty());
  ASSERT_EQ(labels.at("cameras").size(), 4u) << clip;
  for (const char* cam : kCameras) {
    const json& c = labels.at("cameras").at(cam);
    const int width = c.at("width").get<int>();
    const int height = c.at("height").get<int>();
    EXPECT_TRUE(width == 1080 || width == 1088) << clip << " " << cam;
    EXPECT_EQ(height, 1920) << clip << " " << cam;
    const json& frames = c.at("frames");
    ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames)) << clip << " " << cam;
    for (int f = 0; f < kFrames; ++f) {
      const json& e = frames.at(f);
      const std::string where = clip + " " + cam + " frame " + std::to_string(f);
      EXPECT_EQ(e.at("frame").get<int>(), f) << where;
      if (e.at("visible").get<bool>()) {
        expectHead(e, width, height, where);
      } else {
        EXPECT_FALSE(e.contains("x") || e.contains("y"))
            << where << ": invisible head with a position";
      }
      EXPECT_EQ(e.contains("others"), withOthers) << where;
      if (withOthers) {
        for (const json& o : e.at("others")) {
          expectHead(o, width, height, where + " (other)");
        }
      }
      if (f > 0) {
        const json& p = frames.at(f - 1);
        if (p.at("visible").get<bool>() && e.at("visible").get<bool>()) {
          expectSmallStep(p, e, where);
        }
        if (withOthers && p.at("others").size() == 1 && e.at("others").size() == 1) {
          expectSmallStep(p.at("others").at(0), e.at("others").at(0), where + " (other)");
        }
      }
    }
  }
}

TEST(Pose2SimLabels, SinglePersonClipIsComplete) {
  checkClip(kSingle, false);
}

TEST(Pose2SimLabels, MultiPersonClipIsComplete) {
  checkClip(kMulti, true);
}

// The test of the tracker keeping the enrolled person needs both people in every view: the
// README states that the woman's head is labelled in all frames of all cameras and that the two
// labels are distinct people (their centres never closer than half the target's half width).
TEST(Pose2SimLabels, MultiPersonClipLabelsBothPeopleApart) {
  const json labels = loadLabels(kMulti);
  ASSERT_TRUE(labels.contains("cameras"));
  for (const char* cam : kCameras) {
    for (const json& e : labels.at("cameras").at(cam).at("frames")) {
      const std::string where =
          std::string(cam) + " frame " + std::to_string(e.at("frame").get<int>());
      ASSERT_EQ(e.at("others").size(), 1u) << where;
      ASSERT_TRUE(e.at("visible").get<bool>()) << where;
      const json& o = e.at("others").at(0);
      const double d = std::hypot(e.at("x").get<double>() - o.at("x").get<double>(),
                                  e.at("y").get<double>() - o.at("y").get<double>());
      EXPECT_GE(d, 0.5 * e.at("hx").get<double>())
          << where << ": target and other on the same head";
    }
  }
}

TEST(Pose2SimLabels, SizesMatchTheVideos) {
  const fs::path root = sharedDir() / "data" / "multicam";
  if (!fs::exists(root / kSingle / "videos") || !fs::exists(root / kMulti / "videos")) {
    GTEST_SKIP() << "Pose2Sim clips not present under " << root;
  }
  for (const char* clip : {kSingle, kMulti}) {
    const json labels = loadLabels(clip);
    ASSERT_TRUE(labels.contains("cameras"));
    for (const char* cam : kCameras) {
      const fs::path video = root / clip / "videos" / (std::string(cam) + ".mp4");
      cv::VideoCapture cap(video.string());
      ASSERT_TRUE(cap.isOpened()) << video;
      const json& c = labels.at("cameras").at(cam);
      EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)), c.at("width").get<int>())
          << video;
      EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT)), c.at("height").get<int>())
          << video;
      // The container's frame count (exact for these files; decoding all 800 frames is slow).
      EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), kFrames) << video;
    }
  }
}

}  // namespace

// EditorCore with headpose.enabled: head crops are asked of the two best tracking cameras
// only, follow the pair when a camera stops tracking, reach the head-pose service (counted
// in /api/state), and bad crops are rejected and counted without closing the worker.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "fake_jpeg.hpp"
#include "fake_peer.hpp"
#include "roomcast/editor/editor_core.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
constexpr std::int64_t kFrame = 33'333;

using fake::FakePeer;
using fake::trackReport;
using fake::workerHello;

roomcast::RoomConfig room() {
  auto r = fake::classroom();
  r.headpose.enabled = true;
  return r;
}

v1::Envelope crop(const std::string& cam, std::uint64_t seq, std::int64_t t, std::uint32_t x) {
  v1::Envelope e;
  auto* f = e.mutable_frame();
  f->set_camera_id(cam);
  f->set_seq(seq);
  f->set_capture_time_us(t);
  f->set_kind(v1::FRAME_KIND_HEAD_CROP);
  f->set_width_px(100);
  f->set_height_px(100);
  f->set_offset_x_px(x);
  f->set_offset_y_px(150);
  f->set_full_width_px(640);
  f->set_full_height_px(480);
  f->set_jpeg(fake::jpeg(100, 100, "not decodable"));
  return e;
}

}  // namespace

TEST(EditorHeadPose, CropsAreAskedOfTheTwoBestTrackingCamerasAndFollowThePair) {
  EditorCore core(room(), {}, {});
  FakePeer p[3];
  const char* ids[3] = {"cam1", "cam2", "cam3"};
  for (int i = 0; i < 3; ++i) {
    core.onConnect(i + 1, p[i].link(), "a", fake::at(kT0));
    core.onMessage(i + 1, workerHello(ids[i]), fake::at(kT0));
  }
  std::int64_t t = kT0;
  for (int k = 0; k < 10; ++k, t += kFrame) {
    core.onMessage(1, trackReport("cam1", k, t, v1::TRACK_STATUS_TRACKING, 0.5),
                   fake::at(t + 2000));
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.9),
                   fake::at(t + 2000));
    core.onMessage(3, trackReport("cam3", k, t, v1::TRACK_STATUS_TRACKING, 0.7),
                   fake::at(t + 2000));
  }
  ASSERT_TRUE(p[1].lastStreamControl() && p[2].lastStreamControl());
  EXPECT_FALSE(p[0].lastStreamControl()->head_crops());
  EXPECT_TRUE(p[1].lastStreamControl()->head_crops());
  EXPECT_TRUE(p[2].lastStreamControl()->head_crops());
  EXPECT_FLOAT_EQ(p[1].lastStreamControl()->head_crop_fps(), 15.0f);
  EXPECT_FLOAT_EQ(p[1].lastStreamControl()->head_crop_scale(), 2.0f);
  auto s = core.stateJson(fake::at(t));
  EXPECT_EQ(s["head_pose"]["pair"], nlohmann::json::array({"cam2", "cam3"}));
  // cam3 loses the head: cam1 takes its place, cam2 keeps its own.
  for (int k = 10; k < 14; ++k, t += kFrame) {
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.9),
                   fake::at(t + 2000));
    core.onMessage(3, trackReport("cam3", k, t, v1::TRACK_STATUS_LOST, 0.2), fake::at(t + 2000));
    core.onMessage(1, trackReport("cam1", k, t, v1::TRACK_STATUS_TRACKING, 0.5),
                   fake::at(t + 2000));
  }
  EXPECT_TRUE(p[0].lastStreamControl()->head_crops());
  EXPECT_TRUE(p[1].lastStreamControl()->head_crops());
  EXPECT_FALSE(p[2].lastStreamControl()->head_crops());
  s = core.stateJson(fake::at(t));
  EXPECT_EQ(s["head_pose"]["pair"], nlohmann::json::array({"cam1", "cam2"}));

  // Crops: one outside its frame (rejected by the registry, counted, the worker stays), two
  // that reach the service but do not decode (rejected there, counted).
  core.onMessage(1, crop("cam1", 13, t - kFrame, 600), fake::at(t));
  EXPECT_TRUE(p[0].closed.empty());
  EXPECT_GE(core.counters().rejected_values, 1u);
  core.onMessage(1, crop("cam1", 13, t - kFrame, 300), fake::at(t));
  core.onMessage(2, crop("cam2", 13, t - kFrame, 300), fake::at(t));
  for (int i = 0; i < 500; ++i) {
    s = core.stateJson(fake::at(t));
    if (s["head_pose"]["counters"]["crops_rejected"].get<int>() >= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(s["head_pose"]["counters"]["crops"], 2);
  EXPECT_GE(s["head_pose"]["counters"]["crops_rejected"].get<int>(), 1);
  EXPECT_FALSE(s["head_pose"].contains("position_m"));
  EXPECT_EQ(s["cameras"][0]["counters"]["head_crops"], 1);
}

TEST(EditorHeadPose, OffByDefaultNoCropsAsked) {
  auto r = room();
  r.headpose.enabled = false;
  EditorCore core(r, {}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  core.onMessage(1, workerHello("cam2"), fake::at(kT0));
  core.onMessage(1, trackReport("cam2", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9),
                 fake::at(kT0 + 2000));
  ASSERT_TRUE(p.lastStreamControl());
  EXPECT_FALSE(p.lastStreamControl()->head_crops());
  EXPECT_EQ(core.stateJson(fake::at(kT0))["head_pose"]["enabled"], false);
}

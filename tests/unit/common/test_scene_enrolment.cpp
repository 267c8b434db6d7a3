// chooseEnrolmentFrames: one frame per view, the nearest face angle within 30 deg, the head
// wholly visible and large enough.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "roomcast/common/scene_enrolment.hpp"

namespace {

roomcast::SceneTruth frameWith(std::int64_t frame, double angle_deg, double visible = 1.0,
                               double axis_px = 20.0) {
  roomcast::SceneTruth t;
  t.frame = frame;
  roomcast::CameraTruth c;
  c.camera_id = "cam1";
  c.x_px = 100 + frame;
  c.y_px = 80;
  c.hx_px = axis_px;
  c.hy_px = axis_px * 1.2;
  c.face_angle_deg = angle_deg;
  c.visible_fraction = visible;
  t.cameras.push_back(c);
  return t;
}

TEST(SceneEnrolment, PicksTheNearestAngleOfEachView) {
  const std::vector<roomcast::SceneTruth> truth = {frameWith(0, 20), frameWith(1, 5),
                                                   frameWith(2, 80), frameWith(3, 100),
                                                   frameWith(4, 95), frameWith(5, 170)};
  const auto picks = roomcast::chooseEnrolmentFrames(truth, 0);
  ASSERT_EQ(picks.size(), 3u);
  EXPECT_EQ(picks[0].view, "front");
  EXPECT_EQ(picks[0].frame, 1);
  EXPECT_DOUBLE_EQ(picks[0].x_px, 101);
  EXPECT_DOUBLE_EQ(picks[0].hy_px, 24);
  EXPECT_EQ(picks[1].view, "side");
  EXPECT_EQ(picks[1].frame, 4);
  EXPECT_EQ(picks[2].view, "back");
  EXPECT_EQ(picks[2].frame, 5);
}

TEST(SceneEnrolment, LeavesOutViewsSeenTooFarOffHiddenOrSmall) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<roomcast::SceneTruth> truth = {
      frameWith(0, 0, 0.9),       // front, but partly hidden
      frameWith(1, 2, 1.0, 3.0),  // front, but too small
      frameWith(2, 45),           // 45 deg off front and side: neither
      frameWith(3, nan),          // no face angle
      frameWith(4, 178)};
  const auto picks = roomcast::chooseEnrolmentFrames(truth, 0);
  ASSERT_EQ(picks.size(), 1u);
  EXPECT_EQ(picks[0].view, "back");
  EXPECT_TRUE(roomcast::chooseEnrolmentFrames(truth, 1).empty());  // no such camera
}

}  // namespace

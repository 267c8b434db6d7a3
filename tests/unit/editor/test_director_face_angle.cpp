// The director with a head pose: with face_angle_weight > 0 the camera the face looks at
// wins over a higher rho; without a pose (or with weight 0) rho alone decides, as before.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "roomcast/editor/director.hpp"

using roomcast::editor::CameraView;
using roomcast::editor::Director;
using roomcast::editor::DirectorParams;

namespace {

constexpr std::int64_t kFrameUs = 33'333;

DirectorParams params(double weight) {
  DirectorParams p;
  p.min_shot_s = 2.0;
  p.switch_margin = 0.03;
  p.switch_hold_s = 0.4;
  p.wide_camera = "cam1";
  p.face_angle_weight = weight;
  return p;
}

const std::vector<CameraView> kViews{
    {"cam1", true, true, 0.70}, {"cam2", true, true, 0.85}, {"cam3", true, true, 0.80}};
// The face looks at cam3; cam2 sees it from the side.
const std::map<std::string, double> kAngles{{"cam1", 60}, {"cam2", 80}, {"cam3", 5}};

}  // namespace

TEST(DirectorFaceAngle, FirstShotIsTheCameraTheFaceLooksAt) {
  Director d(params(0.3), {"cam1", "cam2", "cam3"});
  d.setFaceAngles(kAngles);
  ASSERT_TRUE(d.update(0, kViews));
  EXPECT_EQ(d.onAir(), "cam3");
}

TEST(DirectorFaceAngle, WithoutAPoseOrWeightRhoDecides) {
  Director off(params(0.0), {"cam1", "cam2", "cam3"});
  off.setFaceAngles(kAngles);
  off.update(0, kViews);
  EXPECT_EQ(off.onAir(), "cam2");
  Director no_pose(params(0.3), {"cam1", "cam2", "cam3"});
  no_pose.update(0, kViews);
  EXPECT_EQ(no_pose.onAir(), "cam2");
  // NaN angles count as no pose for that camera.
  Director nan(params(0.3), {"cam1", "cam2", "cam3"});
  nan.setFaceAngles({{"cam3", std::nan("")}});
  nan.update(0, kViews);
  EXPECT_EQ(nan.onAir(), "cam2");
}

TEST(DirectorFaceAngle, TurningTheHeadCutsAfterTheMinimumShotAndTheHold) {
  Director d(params(0.3), {"cam1", "cam2", "cam3"});
  d.setFaceAngles({{"cam1", 60}, {"cam2", 5}, {"cam3", 110}});
  std::int64_t t = 0;
  for (int i = 0; i < 90; ++i, t += kFrameUs) d.update(t, kViews);
  EXPECT_EQ(d.onAir(), "cam2");
  d.setFaceAngles(kAngles);  // the head turns to cam3
  std::int64_t cut_at = -1;
  for (int i = 0; i < 60; ++i, t += kFrameUs)
    if (d.update(t, kViews) && cut_at < 0) cut_at = t;
  EXPECT_EQ(d.onAir(), "cam3");
  // Not before the hold time.
  EXPECT_GE(cut_at - 90 * kFrameUs, static_cast<std::int64_t>(0.4e6) - kFrameUs);
  ASSERT_EQ(d.cuts().size(), 2u);
}

// The editor's reinit hints as the tracker takes them: bad input refused, samples drawn along
// the line within the image or around the point with its covariance, and whether a box lies
// off the hint.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "blob_scene.hpp"
#include "roomcast/tracking/reinit_hint.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

TEST(ReinitHint, RefusesBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(ReinitHint::line(0, 1, -50, 3, 0.5, {}));
  EXPECT_FALSE(ReinitHint::line(nan, 1, -50, 3, 0.5, {}));
  EXPECT_FALSE(ReinitHint::line(0, 0, -50, 3, 0.5, {}));  // no line
  EXPECT_FALSE(ReinitHint::line(0, 1, -50, -1, 0.5, {}));
  EXPECT_FALSE(ReinitHint::line(0, 1, -50, 3, 0.0, {}));
  EXPECT_FALSE(ReinitHint::line(0, 1, -50, 3, 1.5, {}));
  EXPECT_FALSE(ReinitHint::line(0, 1, -50, 3, 0.5, {-1, 10}));
  EXPECT_TRUE(ReinitHint::point({10, 10}, cv::Matx22d(4, 1, 1, 9), 1.0, {8, 10}));
  EXPECT_TRUE(ReinitHint::point({10, 10}, cv::Matx22d(0, 0, 0, 0), 1.0, {}));   // exact point
  EXPECT_FALSE(ReinitHint::point({10, 10}, cv::Matx22d(4, 5, 5, 4), 1.0, {}));  // indefinite
  EXPECT_FALSE(ReinitHint::point({10, 10}, cv::Matx22d(-1, 0, 0, 4), 1.0, {}));
  EXPECT_FALSE(ReinitHint::point({nan, 10}, cv::Matx22d(4, 0, 0, 4), 1.0, {}));
  EXPECT_FALSE(ReinitHint::point({10, 10}, cv::Matx22d(4, 0, 0, 4), 0.0, {}));
}

TEST(ReinitHint, DrawsAlongTheLineWithinTheImage) {
  // 2 y - 100 = 0, i.e. y = 50, given unnormalised.
  auto hint = ReinitHint::line(0, 2, -100, 2.0, 0.3, {9, 11});
  ASSERT_TRUE(hint);
  EXPECT_TRUE(hint->isLine());
  EXPECT_DOUBLE_EQ(hint->fraction(), 0.3);
  EXPECT_EQ(hint->axes(), cv::Size2d(9, 11));
  ASSERT_TRUE(hint->clipTo({320, 240}));
  cv::RNG rng(3);
  double min_x = 1e9, max_x = -1e9, sum_y = 0, sum_dy2 = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d p = hint->draw(rng);
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    sum_y += p.y;
    sum_dy2 += (p.y - 50) * (p.y - 50);
  }
  EXPECT_GE(min_x, 0.0);
  EXPECT_LT(min_x, 5.0);
  EXPECT_LE(max_x, 319.0);
  EXPECT_GT(max_x, 314.0);
  EXPECT_NEAR(sum_y / n, 50.0, 0.3);
  EXPECT_NEAR(std::sqrt(sum_dy2 / n), 2.0, 0.2);
  // A line below the image leaves nothing to draw.
  auto below = ReinitHint::line(0, 1, -500, 2.0, 0.3, {});
  ASSERT_TRUE(below);
  EXPECT_FALSE(below->clipTo({320, 240}));
}

TEST(ReinitHint, DrawsAroundThePointWithItsCovariance) {
  auto hint = ReinitHint::point({100, 80}, cv::Matx22d(16, 6, 6, 9), 0.5, {});
  ASSERT_TRUE(hint);
  EXPECT_FALSE(hint->isLine());
  ASSERT_TRUE(hint->clipTo({320, 240}));
  cv::RNG rng(4);
  const int n = 4000;
  double mx = 0, my = 0, xx = 0, yy = 0, xy = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d p = hint->draw(rng);
    mx += p.x;
    my += p.y;
    xx += (p.x - 100) * (p.x - 100);
    yy += (p.y - 80) * (p.y - 80);
    xy += (p.x - 100) * (p.y - 80);
  }
  EXPECT_NEAR(mx / n, 100.0, 0.3);
  EXPECT_NEAR(my / n, 80.0, 0.3);
  EXPECT_NEAR(xx / n, 16.0, 1.5);
  EXPECT_NEAR(yy / n, 9.0, 1.0);
  EXPECT_NEAR(xy / n, 6.0, 1.0);
}

TEST(ReinitHint, SaysWhetherABoxLiesOffIt) {
  auto line = ReinitHint::line(0, 1, -50, 2.0, 0.3, {});  // y = 50, 3 sigma = 6 px
  ASSERT_TRUE(line);
  // A 20 x 20 box: half its diagonal is 14.1 px.
  EXPECT_FALSE(line->misses({90, 58, 20, 20}));  // centre 18 px off: within 6 + 14.1
  EXPECT_TRUE(line->misses({90, 71, 20, 20}));   // centre 31 px off
  auto point = ReinitHint::point({100, 100}, cv::Matx22d(16, 0, 0, 4), 0.5, {});
  ASSERT_TRUE(point);
  // The larger axis: sigma 4, 3 sigma = 12 px, + 14.1.
  EXPECT_FALSE(point->misses({115, 90, 20, 20}));  // centre 25 px off
  EXPECT_TRUE(point->misses({118, 90, 20, 20}));   // centre 28 px off
}

// A point hint outside the image (a bad calibration, an editor bug, a wrong camera) is refused
// when no sample drawn from it could be a head in the image; one just outside, within its
// spread or the head's size, is kept.
TEST(ReinitHint, APointOutsideTheImageIsRefused) {
  const cv::Size size(640, 480);
  auto far = ReinitHint::point({5000, -3000}, cv::Matx22d(100, 0, 0, 100), 0.5, {10, 12});
  ASSERT_TRUE(far);
  EXPECT_FALSE(far->clipTo(size));
  auto inside = ReinitHint::point({320, 240}, cv::Matx22d(100, 0, 0, 100), 0.5, {10, 12});
  EXPECT_TRUE(inside->clipTo(size));
  // 40 px right of the image: 3 sigma (30) + the head's 12 reach back in.
  auto near = ReinitHint::point({679, 240}, cv::Matx22d(100, 0, 0, 100), 0.5, {10, 12});
  EXPECT_TRUE(near->clipTo(size));
  auto beyond = ReinitHint::point({700, 240}, cv::Matx22d(100, 0, 0, 100), 0.5, {10, 12});
  EXPECT_FALSE(beyond->clipTo(size));
}

// The tracker given such a hint ignores it (hint_applied false: no sample sent off the image)
// and keeps its target.
TEST(ReinitHint, ATrackerIgnoresAPointHintOutsideTheImage) {
  blob::Scene scene;
  Tracker::Params p;
  p.motion_evidence_width_px = 0;  // the blob scene's head does not move enough for the cue
  auto t = Tracker::create(p, {blob::model("front")});
  t->initAround({blob::pathAt(0, scene.size)}, 2.0);
  TrackResult r = t->update(scene.frame(0));
  ASSERT_EQ(r.status, TrackStatus::Tracking);
  ASSERT_TRUE(t->hintPoint({5000, -3000}, cv::Matx22d(100, 0, 0, 100), 0.8, {18, 23}));
  r = t->update(scene.frame(1));
  EXPECT_FALSE(r.hint_applied);
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  const Ellipse truth = blob::pathAt(1, scene.size);
  EXPECT_LT(std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y), 6.0);
  int off_image = 0;
  for (const auto& s : t->particles())
    off_image += s.x < -100 || s.y < -100 || s.x > scene.size.width + 100 ? 1 : 0;
  EXPECT_EQ(off_image, 0);
}

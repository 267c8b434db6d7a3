// Bad input is a result, not a crash: empty and odd frames, targets at and beyond the
// border, degenerate sizes, models whose bin layout differs from the tracker's.
#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

TEST(Robustness, EmptyAndUnsupportedFramesLeaveTheStateAlone) {
  blob::Scene scene;
  auto t = Tracker::create({}, {blob::model("front")});
  t->initAround({blob::pathAt(0, scene.size)}, 2.0);
  const TrackResult good = t->update(scene.frame(0));
  ASSERT_TRUE(good.frame_ok);
  const TrackResult empty = t->update(cv::Mat());
  EXPECT_FALSE(empty.frame_ok);
  EXPECT_FALSE(empty.error.empty());
  EXPECT_EQ(empty.status, good.status);
  EXPECT_DOUBLE_EQ(empty.estimate.x, good.estimate.x);
  EXPECT_FALSE(t->update(cv::Mat(240, 320, CV_16UC3, cv::Scalar::all(0))).frame_ok);
  EXPECT_FALSE(t->update(cv::Mat(240, 320, CV_8UC2, cv::Scalar::all(0))).frame_ok);
  EXPECT_FALSE(t->update(cv::Mat(2, 2, CV_8UC3, cv::Scalar::all(0))).frame_ok);
  // Still tracking afterwards.
  const TrackResult next = t->update(scene.frame(1));
  EXPECT_TRUE(next.frame_ok);
  EXPECT_EQ(next.status, TrackStatus::Tracking);
}

TEST(Robustness, GrayAndBgraFramesAreAccepted) {
  blob::Scene scene;
  auto t = Tracker::create({}, {blob::model("front")});
  cv::Mat bgra, gray;
  cv::cvtColor(scene.frame(0), bgra, cv::COLOR_BGR2BGRA);
  cv::cvtColor(scene.frame(1), gray, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(t->update(bgra).frame_ok);
  EXPECT_TRUE(t->update(gray).frame_ok);
  // A non-continuous view (a crop) works too.
  cv::Mat big = scene.frame(2);
  EXPECT_TRUE(t->update(big(cv::Rect(10, 10, 200, 150))).frame_ok);  // size change: restarts
}

TEST(Robustness, TargetLeavingThroughTheBorderKeepsTheSamplesInside) {
  cv::Size size(320, 240);
  cv::Mat bg = blob::background(size, 5);
  auto t = Tracker::create({}, {blob::model("front")});
  t->initAround({{160, 120, 18, 23}}, 2.0);
  cv::RNG rng(1);
  for (int i = 0; i < 60; ++i) {
    cv::Mat img = bg.clone();
    blob::drawHead(img, {160.0 + i * 5.0, 120, 18, 23});  // leaves on the right at ~i = 36
    blob::addNoise(img, rng);
    const TrackResult r = t->update(img);
    ASSERT_TRUE(r.frame_ok);
    for (const auto& s : t->particles()) {
      ASSERT_GE(s.x, 0.0);
      ASSERT_LE(s.x, size.width - 1.0);
      ASSERT_GE(s.hx, t->params().min_axis_px);
      ASSERT_TRUE(std::isfinite(s.hy));
    }
    if (i == 25) {
      EXPECT_EQ(r.status, TrackStatus::Tracking);  // half out (x = 285 + 18)
    }
    if (i == 59) {
      EXPECT_NE(r.status, TrackStatus::Tracking);  // wholly out
    }
  }
}

TEST(Robustness, DegenerateInitialSizesAreClampedAndTinyFramesWork) {
  auto t = Tracker::create({}, {blob::model("front")});
  ASSERT_TRUE(t->initAround({{10, 10, 0.6, 500}}, 0.0));
  cv::Mat small(16, 16, CV_8UC3, cv::Scalar(30, 40, 70));
  const TrackResult r = t->update(small);
  EXPECT_TRUE(r.frame_ok);
  for (const auto& s : t->particles()) {
    EXPECT_LE(s.hy, 8.0 + 1e-9);
    EXPECT_LE(s.hy, t->params().max_aspect * s.hx + 1e-9);
  }
}

TEST(Robustness, MismatchedBinLayoutIsAClearError) {
  TargetModel front = blob::model("front");
  TargetModel side;
  blob::Scene scene;
  cv::Mat img = scene.frame(0);
  ASSERT_TRUE(makeTargetModel("side", img, blob::pathAt(0, scene.size),
                              HistogramLayout{16, 16, 16, ColorSpace::Hsv}, side));
  try {
    Tracker::create({}, {front, side});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'side'"), std::string::npos) << what;
    EXPECT_NE(what.find("16x16x16 hsv"), std::string::npos) << what;
    EXPECT_NE(what.find("8x8x8 bgr"), std::string::npos) << what;
  }
  auto t = Tracker::create({}, {front});
  EXPECT_NE(t->setModels({side}), "");
  EXPECT_EQ(t->models().size(), 1u);
  EXPECT_EQ(t->models()[0].view, "front");
  EXPECT_NE(Tracker::validate({}, {}), "");              // no models
  EXPECT_NE(Tracker::validate({}, {front, front}), "");  // duplicate view
  TargetModel bad = front;
  bad.histogram[0] = std::nanf("");
  EXPECT_NE(Tracker::validate({}, {bad}), "");
  Tracker::Params p;
  p.num_particles = 0;
  EXPECT_THROW(Tracker::create(p, {front}), std::invalid_argument);
}

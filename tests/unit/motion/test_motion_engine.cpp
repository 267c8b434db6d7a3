#include <cmath>

#include <gtest/gtest.h>

#include "motion_test_images.hpp"
#include "roomcast/motion/motion_engine.hpp"

namespace rm = roomcast::motion;
namespace rt = roomcast::motion::test;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// Frame i of a plane that moves by `step` per frame: a crop of a large texture.
cv::Mat crop(const cv::Mat& plane, cv::Point at) {
  return plane(cv::Rect(at.x, at.y, 320, 240)).clone();
}

rm::MotionResult step(rm::MotionEngine& engine, const cv::Mat& frame) {
  return engine.step(rm::greyView(frame));
}
}  // namespace

TEST(MotionEngine, FirstFrameHasNoMotion) {
  rm::MotionEngine engine;
  const rm::MotionResult r = step(engine, rt::texture({320, 240}, 1));
  EXPECT_FALSE(r.valid);
  EXPECT_TRUE(r.reselected);
  EXPECT_EQ(engine.blocks().size(), 1u);
}

TEST(MotionEngine, TracksIntegerMotionAcrossReselections) {
  const cv::Mat plane = rt::texture({1000, 700}, 2, 1.5);
  rm::MotionEngine engine;
  // Content moves by d when the crop window moves by -d.
  const cv::Point steps[] = {{3, -2}, {-5, 4}, {0, 0}, {12, 7}, {-16, 16}, {6, -16}};
  cv::Point at(400, 300);
  step(engine, crop(plane, at));
  int reselections = 0;
  for (int i = 0; i < 90; ++i) {
    // 60 frames of mixed steps, then a steady pan that carries the block to the border.
    const cv::Point d = i < 60 ? steps[i % 6] : cv::Point(9, 1);
    at -= d;
    const rm::MotionResult r = step(engine, crop(plane, at));
    ASSERT_TRUE(r.valid) << "frame " << i;
    EXPECT_EQ(r.integer, rm::fromCv(d)) << "frame " << i;
    EXPECT_NEAR(r.dx, d.x, 0.05);
    EXPECT_NEAR(r.dy, d.y, 0.05);
    // An exact match scores 1, halved when the vector lies on the window's edge (+-16).
    const bool on_edge = std::abs(d.x) == 16 || std::abs(d.y) == 16;
    EXPECT_GT(r.confidence, on_edge ? 0.45 : 0.9) << "frame " << i;
    reselections += r.reselected;
  }
  // The moving block reaches the border several times and is chosen again near the centre.
  EXPECT_GE(reselections, 2);
}

TEST(MotionEngine, AdaptiveWindowFollowsSmoothMotion) {
  const cv::Mat plane = rt::texture({1400, 600}, 3, 1.5);
  rm::MotionParams p;
  p.adaptive_window = true;
  rm::MotionEngine engine(p);
  cv::Point at(1000, 200);
  step(engine, crop(plane, at));
  // Accelerates up to 24 px/frame: beyond the full +-16 window, inside the adaptive one.
  for (int i = 0; i < 30; ++i) {
    const cv::Point d(std::min(24, 2 + i), (i % 3) - 1);
    at -= d;
    const rm::MotionResult r = step(engine, crop(plane, at));
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.integer, rm::fromCv(d)) << "frame " << i;
  }
}

TEST(MotionEngine, SubPixelShiftsOfARealImage) {
  cv::Mat img = rt::sample("rubberwhale1.png");
  if (img.empty()) img = rt::texture({320, 240}, 4, 2.0);
  double sq = 0;
  int n = 0;
  for (const cv::Point2d d : {cv::Point2d{0.3, -0.4}, {1.5, 0.25}, {-2.7, 3.1}, {0.0, 0.5}}) {
    rm::MotionEngine engine;
    step(engine, img);
    const rm::MotionResult r = step(engine, rt::warped(img, d, 0.0, {160, 120}));
    ASSERT_TRUE(r.valid);
    sq += (r.dx - d.x) * (r.dx - d.x) + (r.dy - d.y) * (r.dy - d.y);
    ++n;
    EXPECT_NEAR(r.dx, d.x, 0.25);
    EXPECT_NEAR(r.dy, d.y, 0.25);
  }
  EXPECT_LT(std::sqrt(sq / n), 0.15);
}

TEST(MotionEngine, RotationFromTwoBlocks) {
  const cv::Mat plane = rt::texture({480, 400}, 5, 2.0);
  rm::MotionParams p;
  p.mode = rm::MotionMode::Rotation;
  rm::MotionEngine engine(p);
  const cv::Point2d centre(240, 200);
  auto frame = [&](double deg, cv::Point2d t) {
    return rt::warped(plane, t, deg, centre)(cv::Rect(80, 80, 320, 240)).clone();
  };
  step(engine, frame(0, {0, 0}));
  ASSERT_EQ(engine.blocks().size(), 2u);
  double angle = 0;
  cv::Point2d t(0, 0);
  int last_level = 0;
  for (int i = 0; i < 25; ++i) {
    const double da = (i < 15) ? 2.0 : -3.0;
    angle += da;
    t += cv::Point2d(1.0, -0.5);
    const rm::MotionResult r = step(engine, frame(angle, t));
    ASSERT_TRUE(r.valid) << "frame " << i;
    EXPECT_NEAR(r.dtheta / kDeg, da, 0.5) << "frame " << i;
    EXPECT_NEAR(r.theta / kDeg, angle, 1.5) << "frame " << i;
    // Level k covers k*15 deg +- 7.5 deg, left only 3 deg beyond that.
    // On the way up level 1 starts past 10.5 deg and level 2 past 25.5 deg; on the way down
    // level 2 is kept until the angle is below 22.5 - 3 = 19.5 deg.
    if (i < 15 && angle > 11.5 && angle < 24.5) {
      EXPECT_EQ(r.rotation_level, 1) << angle;
    }
    if (i < 15 && angle > 27.0) {
      EXPECT_EQ(r.rotation_level, 2) << angle;
    }
    if (i >= 15 && angle > 20.5) {
      EXPECT_EQ(r.rotation_level, 2) << angle;
    }
    if (i >= 15 && angle < 18.5 && angle > 11.5) {
      EXPECT_EQ(r.rotation_level, 1) << angle;
    }
    EXPECT_LE(std::abs(r.rotation_level - last_level), 1);
    last_level = r.rotation_level;
  }
  EXPECT_EQ(last_level, 0);  // back to 30 - 30 = 0 deg
}

TEST(RotationQuantiser, HysteresisKeepsTheLevel) {
  rm::RotationQuantiser q({7, 15.0, 3.0});
  EXPECT_EQ(q.update(8.0), 0);  // past the 7.5 boundary, not past the margin
  EXPECT_EQ(q.update(10.6), 1);
  EXPECT_EQ(q.update(6.0), 1);  // small error back below 7.5 keeps level 1
  EXPECT_EQ(q.update(4.0), 0);
  EXPECT_EQ(q.update(200.0), 3);  // clamped to (7 - 1) / 2
  EXPECT_EQ(q.update(-200.0), -3);
}

TEST(MotionEngine, FlatFrameIsLowConfidence) {
  rm::MotionEngine engine;
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(100));
  step(engine, flat);
  const rm::MotionResult r = step(engine, flat);
  ASSERT_TRUE(r.valid);
  EXPECT_LE(r.confidence, 0.5);
  EXPECT_EQ(r.integer, (rm::Point{0, 0}));
}

#include <gtest/gtest.h>

#include <cmath>

#include "roomcast/input/pointer_filter.hpp"

using roomcast::input::PointerFilter;

namespace {

constexpr double kDt = 1.0 / 30.0;

// Gain, curve and envelope out of the way unless a test sets them.
PointerFilter::Params linear(double gain = 1.0) {
  PointerFilter::Params p;
  p.gain = gain;
  p.accel_exponent = 1.0;
  p.max_speed_px_s = 1e6;
  p.max_accel_px_s2 = 1e9;
  p.invert_x = false;
  p.invert_y = false;
  return p;
}

}  // namespace

TEST(PointerFilter, LinearGainScalesMotion) {
  PointerFilter f(linear(2.0));
  auto out = f.step(3, -1, kDt);
  EXPECT_EQ(out.dx_px, 6);
  EXPECT_EQ(out.dy_px, -2);
}

TEST(PointerFilter, InvertFlipsEachAxis) {
  auto p = linear();
  p.invert_x = true;
  PointerFilter f(p);
  auto out = f.step(5, 7, kDt);
  EXPECT_EQ(out.dx_px, -5);
  EXPECT_EQ(out.dy_px, 7);
}

TEST(PointerFilter, SlowMotionIsCarriedNotLost) {
  PointerFilter f(linear());
  int total_x = 0, total_y = 0;
  for (int i = 0; i < 300; ++i) {
    auto out = f.step(0.1, -0.05, kDt);
    total_x += out.dx_px;
    total_y += out.dy_px;
  }
  EXPECT_NEAR(total_x, 30, 1);
  EXPECT_NEAR(total_y, -15, 1);
}

TEST(PointerFilter, CurveGivesFineSlowAndFastLargeMotion) {
  auto p = linear(4.0);
  p.accel_exponent = 1.5;
  p.accel_ref_speed_px_s = 100;
  PointerFilter f(p);
  EXPECT_NEAR(f.curveSpeed(100), 400, 1e-9);      // gain holds at the reference speed
  EXPECT_LT(f.curveSpeed(25) / 25, 4.0 * 0.6);    // slower: finer than the gain
  EXPECT_GT(f.curveSpeed(400) / 400, 4.0 * 1.9);  // faster: coarser
  // Over many slow frames the carried remainder adds up to the curve's prediction.
  double moved = 0;
  for (int i = 0; i < 600; ++i) moved += f.step(0.5, 0, kDt).dx_px;  // 15 camera px/s
  EXPECT_NEAR(moved, f.curveSpeed(15) * 600 * kDt, 1.0);
}

TEST(PointerFilter, SpeedIsClippedToTheEnvelope) {
  auto p = linear(10.0);
  p.max_speed_px_s = 1000;
  PointerFilter f(p);
  for (int i = 0; i < 10; ++i) {
    auto out = f.step(100, 100, kDt);  // asks for ~42000 px/s
    EXPECT_TRUE(out.speed_clipped);
    EXPECT_LE(std::hypot(out.vx_px_s, out.vy_px_s), 1000 + 1e-6);
    EXPECT_LE(std::hypot(out.dx_px, out.dy_px), 1000 * kDt + 1.5);
  }
}

TEST(PointerFilter, AccelerationFromRestIsRamped) {
  auto p = linear(1.0);
  p.max_accel_px_s2 = 30000;  // 1000 px/s per 1/30 s frame
  PointerFilter f(p);
  const double want = 300 / kDt;  // 9000 px/s
  for (int i = 1; i <= 5; ++i) {
    auto out = f.step(300, 0, kDt);
    EXPECT_TRUE(out.accel_clipped);
    EXPECT_NEAR(out.vx_px_s, 1000.0 * i, 1e-6) << "frame " << i;
    EXPECT_LT(out.vx_px_s, want);
  }
}

TEST(PointerFilter, BrakingIsImmediate) {
  auto p = linear(1.0);
  p.max_accel_px_s2 = 30000;
  PointerFilter f(p);
  for (int i = 0; i < 20; ++i) f.step(100, 0, kDt);  // cruising at 3000 px/s
  ASSERT_NEAR(f.vx(), 3000, 1e-6);
  auto out = f.step(0, 0, kDt);  // the hand stops: no overshoot
  EXPECT_EQ(out.dx_px, 0);
  EXPECT_FALSE(out.accel_clipped);
  EXPECT_DOUBLE_EQ(out.vx_px_s, 0);
}

TEST(PointerFilter, ReversalAndSidewaysSpikeAreLimited) {
  auto p = linear(1.0);
  p.max_accel_px_s2 = 30000;  // r = 1000 px/s per frame
  PointerFilter f(p);
  for (int i = 0; i < 20; ++i) f.step(100, 0, kDt);
  auto side = f.step(100, 100, kDt);  // a bad match jumps sideways
  EXPECT_TRUE(side.accel_clipped);
  EXPECT_NEAR(side.vx_px_s, 3000, 1e-6);
  EXPECT_NEAR(side.vy_px_s, 1000, 1e-6);

  PointerFilter g(p);
  for (int i = 0; i < 20; ++i) g.step(100, 0, kDt);
  auto back = g.step(-100, 0, kDt);  // reversal: brake to rest, then at most r the other way
  EXPECT_NEAR(back.vx_px_s, -1000, 1e-6);
}

TEST(PointerFilter, ResetDropsVelocityAndRemainder) {
  auto p = linear(1.0);
  p.max_accel_px_s2 = 30000;
  PointerFilter f(p);
  for (int i = 0; i < 20; ++i) f.step(100.4, 0, kDt);
  f.reset();
  EXPECT_EQ(f.vx(), 0);
  auto out = f.step(100, 0, kDt);  // ramps from rest again
  EXPECT_NEAR(out.vx_px_s, 1000, 1e-6);
  PointerFilter h(linear());
  h.step(0.4, 0, kDt);
  h.reset();
  EXPECT_EQ(h.step(0.4, 0, kDt).dx_px, 0);  // the earlier 0.4 px did not survive the reset
}

TEST(PointerFilter, ZeroOrNegativeDtMovesNothing) {
  PointerFilter f(linear());
  EXPECT_EQ(f.step(10, 10, 0).dx_px, 0);
  EXPECT_EQ(f.step(10, 10, -1).dy_px, 0);
}

TEST(PointerFilter, FromConfigCopiesTheMouseSection) {
  roomcast::MouseSection m;
  m.gain = 2.5;
  m.accel_exponent = 1.1;
  m.accel_ref_speed_px_s = 80;
  m.max_speed_px_s = 123;
  m.max_accel_px_s2 = 456;
  m.invert_x = false;
  m.invert_y = true;
  auto p = PointerFilter::Params::fromConfig(m);
  EXPECT_EQ(p.gain, 2.5);
  EXPECT_EQ(p.accel_exponent, 1.1);
  EXPECT_EQ(p.accel_ref_speed_px_s, 80);
  EXPECT_EQ(p.max_speed_px_s, 123);
  EXPECT_EQ(p.max_accel_px_s2, 456);
  EXPECT_FALSE(p.invert_x);
  EXPECT_TRUE(p.invert_y);
}

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <random>

#include <gtest/gtest.h>

#include "roomcast/imu/imu.hpp"

using namespace roomcast::imu;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(Imu, RollFromGravityRoundTrip) {
  for (double roll = -180; roll < 180; roll += 7.5) {
    ImuReading r;
    r.accel = accelForRoll(roll, 10);
    GravityFilter f;
    f.update(r);
    ASSERT_TRUE(f.ready());
    EXPECT_NEAR(std::remainder(f.rollDeg() - roll, 360.0), 0.0, 1e-6) << roll;
  }
}

TEST(Imu, RollUndefinedWhenLookingStraightDown) {
  EXPECT_FALSE(rollFromGravity({0, 0, 1}).has_value());
  EXPECT_TRUE(rollFromGravity({0, 1, 0}).has_value());
}

TEST(Imu, AxisMapPermutesAndFlips) {
  AxisMap m("-y,x,z");
  const Vec3 c = m.toCamera({1, 2, 3});
  EXPECT_EQ(c, Vec3(-2, 1, 3));
  EXPECT_THROW(AxisMap("x,x,z"), std::invalid_argument);
  EXPECT_THROW(AxisMap("x,y"), std::invalid_argument);
  EXPECT_THROW(AxisMap("a,b,c"), std::invalid_argument);
}

TEST(Imu, LowPassConvergesAndRejectsNoise) {
  GravityFilter f;
  ImuReading r;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1.0);
  for (int i = 0; i < 300; ++i) {
    r.time_s = i * 0.01;
    r.accel = accelForRoll(30) + Vec3(n(rng), n(rng), n(rng));
    f.update(r);
  }
  EXPECT_NEAR(f.rollDeg(), 30.0, 2.0);
}

TEST(Imu, ComplementaryFilterFollowsGyroDuringShake) {
  // The device rolls at 90 deg/s about the optical axis; the accelerometer is disturbed by
  // hand shake. With the gyro the estimate follows the roll closely.
  GravityFilter::Params p;
  p.time_constant_s = 1.0;
  GravityFilter with_gyro(p, AxisMap{});
  p.use_gyro = false;
  GravityFilter accel_only(p, AxisMap{});
  const double rate = 90.0;
  for (int i = 0; i <= 100; ++i) {
    ImuReading r;
    r.time_s = i * 0.01;
    r.accel = accelForRoll(rate * r.time_s);
    // Gravity turning towards +x in the image = the device turning about +z (optical axis).
    r.gyro = {0, 0, rate * kPi / 180.0};
    r.has_gyro = true;
    with_gyro.update(r);
    accel_only.update(r);
  }
  EXPECT_NEAR(with_gyro.rollDeg(), 90.0, 3.0);
  EXPECT_LT(accel_only.rollDeg(), 80.0);  // the low-pass alone lags behind
}

TEST(Imu, CsvReplay) {
  const auto path = std::filesystem::temp_directory_path() / "roomcast_imu_test.csv";
  {
    std::ofstream out(path);
    out << "t,ax,ay,az\n0.00,0,-9.81,0\n0.01,0.1,-9.8,0.2\n0.02,1,2,3,0.1,0.2,0.3\n";
  }
  CsvImuSource src(path.string());
  ASSERT_TRUE(src.open()) << src.error();
  auto a = src.read();
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->accel[1], -9.81);
  src.read();
  auto c = src.read();
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->has_gyro);
  EXPECT_DOUBLE_EQ(c->gyro[2], 0.3);
  EXPECT_FALSE(src.read());
  {
    std::ofstream out(path);
    out << "0,1,2\n";
  }
  CsvImuSource bad(path.string());
  EXPECT_FALSE(bad.open());
  EXPECT_NE(bad.error().find(":1: expected 4 or 7 columns"), std::string::npos) << bad.error();
  std::filesystem::remove(path);
}

TEST(Imu, IioSysfsLayout) {
  const auto dir = std::filesystem::temp_directory_path() / "roomcast_iio_device0";
  std::filesystem::create_directories(dir);
  auto put = [&](const char* name, const char* v) { std::ofstream(dir / name) << v << "\n"; };
  put("in_accel_x_raw", "0");
  put("in_accel_y_raw", "-1000");
  put("in_accel_z_raw", "0");
  put("in_accel_scale", "0.00981");
  auto src = makeImuSource("iio:" + dir.string());
  ASSERT_TRUE(src->open()) << src->error();
  auto r = src->read();
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->accel[1], -9.81, 1e-9);
  EXPECT_FALSE(r->has_gyro);
  std::filesystem::remove(dir / "in_accel_y_raw");
  EXPECT_FALSE(src->read());  // unplugged: an error, not a crash
  EXPECT_NE(src->error().find("stopped answering"), std::string::npos);
  std::filesystem::remove_all(dir);
  auto missing = makeImuSource("iio:/nonexistent/iio:device9");
  EXPECT_FALSE(missing->open());
  EXPECT_THROW(makeImuSource("bluetooth:x"), std::invalid_argument);
}

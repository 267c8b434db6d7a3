// The block matcher's 16-pixel SSD kernel (client/motion/src/ssd_kernel.hpp, internal): the
// SIMD path this build uses returns the scalar loop's integer on every input, including the
// extremes (|t - c| = 255 in every lane) and unaligned rows.
#include <array>
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include "ssd_kernel.hpp"

namespace rd = roomcast::motion::detail;

TEST(SsdKernel, SimdPathEqualsTheScalarLoop) {
#ifdef ROOMCAST_MOTION_SIMD
  RecordProperty("simd", ROOMCAST_MOTION_SIMD);
#else
  RecordProperty("simd", "none (scalar loop)");
#endif
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> u(0, 255);
  alignas(16) std::array<std::uint8_t, 64> t{}, c{};
  for (int trial = 0; trial < 20000; ++trial) {
    for (auto& v : t) v = static_cast<std::uint8_t>(u(rng));
    for (auto& v : c) v = static_cast<std::uint8_t>(u(rng));
    const int off_t = trial % 17, off_c = (trial / 17) % 17;  // unaligned loads too
    ASSERT_EQ(rd::ssd16(t.data() + off_t, c.data() + off_c),
              rd::ssd16Scalar(t.data() + off_t, c.data() + off_c))
        << "trial " << trial;
  }
  t.fill(0);
  c.fill(255);
  EXPECT_EQ(rd::ssd16(t.data(), c.data()), 16 * 255 * 255);
  EXPECT_EQ(rd::ssd16(c.data(), t.data()), 16 * 255 * 255);
  EXPECT_EQ(rd::ssd16(c.data(), c.data()), 0);
}

TEST(SsdKernel, RowSsdCoversEveryPixelOfTheRow) {
  std::mt19937 rng(6);
  std::uniform_int_distribution<int> u(0, 255);
  std::array<std::uint8_t, 32> t{}, c{};
  for (int trial = 0; trial < 2000; ++trial) {
    for (auto& v : t) v = static_cast<std::uint8_t>(u(rng));
    for (auto& v : c) v = static_cast<std::uint8_t>(u(rng));
    auto scalar = [&](int b) {
      std::int32_t s = 0;
      for (int x = 0; x < b; ++x) s += (t[x] - c[x]) * (t[x] - c[x]);
      return s;
    };
    ASSERT_EQ(rd::rowSsd<17>(t.data(), c.data(), 17), scalar(17));
    ASSERT_EQ(rd::rowSsd<15>(t.data(), c.data(), 15), scalar(15));
    ASSERT_EQ(rd::rowSsd<0>(t.data(), c.data(), 23), scalar(23));
  }
}

// The engine's own atan2 (src/portable_math.hpp), which keeps the native and WebAssembly
// vectors bit for bit equal: it is atan2 (within one unit in the last place of the C
// library's, every special case the same).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "portable_math.hpp"

namespace {

std::int64_t ulpsApart(double a, double b) {
  std::int64_t ia = 0, ib = 0;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  if (ia < 0) ia = std::numeric_limits<std::int64_t>::min() - ia;
  if (ib < 0) ib = std::numeric_limits<std::int64_t>::min() - ib;
  return ia > ib ? ia - ib : ib - ia;
}

TEST(PortableMath, Atan2WithinOneUlpOfTheCLibrary) {
  using roomcast::motion::detail::atan2Portable;
  std::int64_t worst = 0;
  for (int i = -200; i <= 200; ++i) {
    for (int j = -200; j <= 200; ++j) {
      const double y = i * 0.37 + j * 1e-3, x = j * 0.53 - i * 1e-4;
      const std::int64_t d = ulpsApart(atan2Portable(y, x), std::atan2(y, x));
      worst = std::max(worst, d);
    }
  }
  // glibc's atan2 and msun's differ in the last bit on about a sixth of these angles: the
  // reason the engine carries its own rather than the C library's.
  EXPECT_LE(worst, 1);
}

TEST(PortableMath, Atan2SpecialCasesAsTheCLibrary) {
  using roomcast::motion::detail::atan2Portable;
  const double inf = std::numeric_limits<double>::infinity();
  const double cases[][2] = {{0.0, 1.0},       {-0.0, 1.0},  {0.0, -1.0}, {-0.0, -1.0},
                             {1.0, 0.0},       {-1.0, 0.0},  {inf, inf},  {-inf, inf},
                             {inf, -inf},      {-inf, -inf}, {1.0, inf},  {-1.0, inf},
                             {1.0, -inf},      {-1.0, -inf}, {inf, 2.0},  {1e300, 1e-300},
                             {1e-300, -1e300}, {2.0, 1.0},   {-3.0, 1.0}};
  for (const auto& c : cases) {
    const double got = atan2Portable(c[0], c[1]), want = std::atan2(c[0], c[1]);
    EXPECT_EQ(std::signbit(got), std::signbit(want)) << c[0] << ", " << c[1];
    EXPECT_LE(ulpsApart(got, want), 1) << c[0] << ", " << c[1];
  }
  EXPECT_TRUE(std::isnan(atan2Portable(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(atan2Portable(1.0, std::nan(""))));
}

}  // namespace

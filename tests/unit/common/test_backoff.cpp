// Backoff: the reconnect delays of the editor's clients (worker uplink, handheld link).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/common/backoff.hpp"

using roomcast::Backoff;

TEST(Backoff, GrowsExponentiallyUpToTheCapWithJitter) {
  Backoff b(Backoff::Params{0.1, 2.0, 2.0, 0.5}, 7);
  double previous_base = 0;
  for (int i = 0; i < 12; ++i) {
    const double base = std::min(2.0, 0.1 * std::pow(2.0, i));
    const double d = b.nextDelayS();
    EXPECT_LE(d, base + 1e-12) << i;
    EXPECT_GE(d, base * 0.5 - 1e-12) << i;
    EXPECT_GE(base, previous_base);
    previous_base = base;
  }
  EXPECT_EQ(b.attempts(), 12);
  b.reset();
  EXPECT_LE(b.nextDelayS(), 0.1);
}

TEST(Backoff, JitterSpreadsWorkersApart) {
  Backoff a(Backoff::Params{}, 1), b(Backoff::Params{}, 2);
  int differ = 0;
  for (int i = 0; i < 5; ++i) differ += a.nextDelayS() != b.nextDelayS();
  EXPECT_GE(differ, 4);
}

// ClockSync: NTP-style offset from ping/pong rounds, the smallest round trip wins.
#include <gtest/gtest.h>

#include "roomcast/worker/clock_sync.hpp"

using roomcast::worker::ClockSync;

namespace {

// One round against an editor whose clock is `offset` ahead, with one-way delays `up` and
// `down` and `hold` spent in the editor between receipt and reply; local send time t0.
void round(ClockSync& c, std::int64_t t0, std::int64_t offset, std::int64_t up, std::int64_t down,
           std::int64_t hold = 20) {
  const std::int64_t t1 = t0 + up + offset;
  const std::int64_t t2 = t1 + hold;
  const std::int64_t t3 = t0 + up + hold + down;
  c.addRound(t0, t1, t2, t3);
}

}  // namespace

TEST(ClockSync, NoEstimateBeforeTheFirstRound) {
  ClockSync c;
  EXPECT_FALSE(c.hasEstimate());
  EXPECT_EQ(c.toEditorTime(1000), 1000);
}

TEST(ClockSync, SymmetricDelaysGiveTheExactOffset) {
  ClockSync c;
  round(c, 1'000'000, 5'000'000, 300, 300);
  ASSERT_TRUE(c.hasEstimate());
  EXPECT_EQ(c.offsetUs(), 5'000'000);
  EXPECT_EQ(c.best().rtt_us, 600);
  EXPECT_EQ(c.toEditorTime(2'000'000), 7'000'000);
  round(c, 2'000'000, -3'000'000, 300, 300);  // negative offsets too
}

TEST(ClockSync, KeepsTheRoundWithTheSmallestRoundTrip) {
  ClockSync c;
  const std::int64_t offset = 123'456;
  round(c, 0, offset, 5'000, 200);        // queued on the way up: skewed by +2.4 ms
  round(c, 100'000, offset, 150, 150);    // fast and symmetric
  round(c, 200'000, offset, 200, 9'000);  // queued on the way down
  EXPECT_EQ(c.offsetUs(), offset);
  EXPECT_EQ(c.best().rtt_us, 300);
}

TEST(ClockSync, OldRoundsLeaveTheWindow) {
  ClockSync c(ClockSync::Params{3, 2'000'000});
  round(c, 0, 1000, 50, 50);  // the best round, but it will age out
  for (int i = 1; i <= 3; ++i) round(c, i * 1'000'000, 2000, 400, 400);
  EXPECT_EQ(c.rounds(), 3u);
  EXPECT_EQ(c.offsetUs(), 2000);  // follows a clock that moved
}

TEST(ClockSync, RejectsInconsistentAndSlowRounds) {
  ClockSync c(ClockSync::Params{8, 10'000});
  EXPECT_FALSE(c.addRound(100, 50, 40, 200));    // reply before receipt
  EXPECT_FALSE(c.addRound(100, 150, 160, 90));   // pong before ping
  EXPECT_FALSE(c.addRound(0, 10, 20'000, 100));  // editor hold longer than the round trip
  EXPECT_FALSE(c.addRound(0, 10, 20, 50'000));   // slower than max_rtt_us
  EXPECT_FALSE(c.hasEstimate());
  EXPECT_TRUE(c.addRound(0, 10, 20, 40));
}

TEST(ClockSync, WallClockMicrosecondsDoNotOverflow) {
  ClockSync c;
  const std::int64_t now = 1'800'000'000'000'000;  // 2027 in microseconds
  round(c, now, 4'000'000'000'000, 250, 250);
  EXPECT_EQ(c.offsetUs(), 4'000'000'000'000);
}

TEST(ClockSync, AClockStepIsFollowedAtTheNextRound) {
  // The editor's wall clock steps back 60 s (NTP): the rounds before it, however fast, no
  // longer describe its clock; reports stamped with their offset would be 60 s in its future.
  ClockSync c;
  round(c, 0, 5'000, 50, 50);  // the fastest round of the window
  for (int i = 1; i < 6; ++i) round(c, i * 3'000'000, 5'000, 300, 300);
  ASSERT_EQ(c.offsetUs(), 5'000);
  round(c, 18'000'000, 5'000 - 60'000'000, 400, 400);
  EXPECT_EQ(c.offsetUs(), 5'000 - 60'000'000);
  EXPECT_EQ(c.rounds(), 1u);
  EXPECT_EQ(c.steps(), 1u);
  // Rounds after the step are judged among themselves again.
  round(c, 21'000'000, 5'000 - 60'000'000, 100, 100);
  EXPECT_EQ(c.rounds(), 2u);
  EXPECT_EQ(c.best().rtt_us, 200);
  // Jitter within the round trips is no step.
  round(c, 24'000'000, 5'000 - 60'000'000 + 300, 2'000, 200);
  EXPECT_EQ(c.rounds(), 3u);
  EXPECT_EQ(c.steps(), 1u);
}

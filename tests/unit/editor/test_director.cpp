// The director on scripted report sequences: who is on air, when it cuts, and why.
#include <gtest/gtest.h>

#include "roomcast/editor/director.hpp"

using roomcast::editor::CameraView;
using roomcast::editor::Director;
using roomcast::editor::DirectorParams;

namespace {

constexpr std::int64_t kFrameUs = 33'333;

DirectorParams params() {
  DirectorParams p;
  p.min_shot_s = 2.0;
  p.switch_margin = 0.03;
  p.switch_hold_s = 0.4;
  p.lost_grace_s = 0.5;
  p.wide_camera = "cam1";
  return p;
}

CameraView view(const std::string& id, bool tracking, double rho, bool online = true) {
  return CameraView{id, online, tracking, rho};
}

// Runs `frames` frames at 30 fps from `t0`, all with the same views; returns the time after.
std::int64_t run(Director& d, std::int64_t t0, int frames, const std::vector<CameraView>& views) {
  for (int i = 0; i < frames; ++i) d.update(t0 + i * kFrameUs, views);
  return t0 + frames * kFrameUs;
}

}  // namespace

TEST(Director, FirstShotIsTheBestTrackingCamera) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  auto cut =
      d.update(0, {view("cam1", true, 0.6), view("cam2", true, 0.9), view("cam3", true, 0.7)});
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->to, "cam2");
  EXPECT_EQ(d.onAir(), "cam2");
  EXPECT_NE(cut->reason.find("first shot"), std::string::npos);
}

TEST(Director, WideCameraWhenNobodyTracks) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  d.update(0, {view("cam1", false, 0.2), view("cam2", false, 0.3), view("cam3", false, 0.1)});
  EXPECT_EQ(d.onAir(), "cam1");
}

// The editor starts before its workers: no shot while no camera is online, then the first
// camera that comes (the wide one is not there yet), and no "went offline" cut after it.
TEST(Director, NoShotUntilACameraIsOnline) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  auto off = [](const char* id) { return CameraView{id, false, false, 0}; };
  EXPECT_FALSE(d.update(0, {off("cam1"), off("cam2"), off("cam3")}));
  EXPECT_EQ(d.onAir(), "");
  const auto cut = d.update(kFrameUs, {off("cam1"), off("cam2"), view("cam3", false, 0.1)});
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->to, "cam3");
  EXPECT_NE(cut->reason.find("wide camera cam1 is offline"), std::string::npos) << cut->reason;
  run(d, 2 * kFrameUs, 30, {view("cam1", false, 0.1), off("cam2"), view("cam3", false, 0.1)});
  EXPECT_EQ(d.onAir(), "cam3");
  EXPECT_EQ(d.cuts().size(), 1u);
}

TEST(Director, ChallengerMustBeatByMarginForHold) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam2", true, 0.80), view("cam3", true, 0.70)});
  ASSERT_EQ(d.onAir(), "cam2");
  // Better, but not by the margin: never cuts.
  t = run(d, t, 120, {view("cam2", true, 0.80), view("cam3", true, 0.82)});
  EXPECT_EQ(d.onAir(), "cam2");
  // Behind, then better by the margin, but only for 0.3 s, then behind again: no cut.
  t = run(d, t, 30, {view("cam2", true, 0.80), view("cam3", true, 0.70)});
  t = run(d, t, 9, {view("cam2", true, 0.80), view("cam3", true, 0.90)});
  t = run(d, t, 3, {view("cam2", true, 0.80), view("cam3", true, 0.78)});
  EXPECT_EQ(d.onAir(), "cam2");
  // Better by the margin for longer than the hold: cut, with the reason.
  const std::int64_t start = t;
  t = run(d, t, 20, {view("cam2", true, 0.80), view("cam3", true, 0.90)});
  EXPECT_EQ(d.onAir(), "cam3");
  ASSERT_EQ(d.cuts().size(), 2u);
  const auto& cut = d.cuts().back();
  EXPECT_EQ(cut.from, "cam2");
  EXPECT_EQ(cut.to, "cam3");
  EXPECT_GE(cut.time_us - start, 400'000);
  EXPECT_LT(cut.time_us - start, 400'000 + 2 * kFrameUs);
  EXPECT_NE(cut.reason.find("beat cam2"), std::string::npos);
}

// Frame-to-frame noise: the challenger is ahead at every frame and by the margin on average,
// but only every other frame by the full margin. A margin required at every frame would
// never cut (the on-air camera stays, for seconds, the less frontal one).
TEST(Director, NoisyLeadByTheMarginOnAverageCutsAfterTheHold) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam2", true, 0.80), view("cam3", true, 0.70)});
  ASSERT_EQ(d.onAir(), "cam2");
  const std::int64_t start = t;
  for (int k = 0; k < 30 && d.onAir() == "cam2"; ++k)
    t = run(d, t, 1, {view("cam2", true, 0.80), view("cam3", true, k % 2 ? 0.82 : 0.85)});
  EXPECT_EQ(d.onAir(), "cam3");
  EXPECT_GE(d.cuts().back().time_us - start, 400'000);
  EXPECT_LT(d.cuts().back().time_us - start, 400'000 + 2 * kFrameUs);
  // The same lead, but behind once within the hold: no cut.
  Director e(params(), {"cam1", "cam2", "cam3"});
  t = run(e, 0, 90, {view("cam2", true, 0.80), view("cam3", true, 0.70)});
  for (int k = 0; k < 60; ++k)
    t = run(e, t, 1, {view("cam2", true, 0.80), view("cam3", true, k % 10 == 9 ? 0.79 : 0.85)});
  EXPECT_EQ(e.onAir(), "cam2");
}

TEST(Director, NoShotShorterThanMinimum) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  // The best camera flips every 0.5 s for 20 s: the programme must not follow faster than
  // the minimum shot length.
  std::int64_t t = 0;
  for (int k = 0; k < 40; ++k) {
    const bool two = k % 2 == 0;
    t = run(d, t, 15, {view("cam2", true, two ? 0.9 : 0.6), view("cam3", true, two ? 0.6 : 0.9)});
  }
  EXPECT_GE(d.shortestShotS(), 2.0 - 1e-9);
  // Slower flips (every 3 s) are followed.
  Director slow(params(), {"cam1", "cam2", "cam3"});
  t = 0;
  for (int k = 0; k < 6; ++k) {
    const bool two = k % 2 == 0;
    t = run(slow, t, 90,
            {view("cam2", true, two ? 0.9 : 0.6), view("cam3", true, two ? 0.6 : 0.9)});
  }
  EXPECT_GE(slow.cuts().size(), 6u);
  EXPECT_GE(slow.shortestShotS(), 2.0 - 1e-9);
}

TEST(Director, LostOnAirCameraHasGraceThenBestTrackerTakesOver) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam2", true, 0.9), view("cam3", true, 0.7)});
  ASSERT_EQ(d.onAir(), "cam2");
  // cam2 loses the target for 0.3 s (its estimate still looks like the face): stays on air.
  t = run(d, t, 9, {view("cam2", false, 0.9), view("cam3", true, 0.7)});
  EXPECT_EQ(d.onAir(), "cam2");
  t = run(d, t, 30, {view("cam2", true, 0.9), view("cam3", true, 0.7)});
  // Now for good: cam3 takes over after the grace plus the hold.
  const std::int64_t lost = t;
  t = run(d, t, 60, {view("cam2", false, 0.9), view("cam3", true, 0.7)});
  EXPECT_EQ(d.onAir(), "cam3");
  const auto& cut = d.cuts().back();
  EXPECT_NE(cut.reason.find("lost the target"), std::string::npos) << cut.reason;
  EXPECT_GE(cut.time_us - lost, 500'000 + 400'000 - kFrameUs);
  EXPECT_LE(cut.time_us - lost, 500'000 + 400'000 + 2 * kFrameUs);
}

TEST(Director, LostOnAirCameraWhoseRhoDropsIsBeatenAfterTheHold) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam2", true, 0.9), view("cam3", true, 0.7)});
  const std::int64_t lost = t;
  t = run(d, t, 30, {view("cam2", false, 0.3), view("cam3", true, 0.7)});
  EXPECT_EQ(d.onAir(), "cam3");
  EXPECT_GE(d.cuts().back().time_us - lost, 400'000 - kFrameUs);
  EXPECT_LE(d.cuts().back().time_us - lost, 400'000 + kFrameUs);
}

TEST(Director, NobodyTracksCutsToWide) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam1", false, 0.1), view("cam2", true, 0.9)});
  ASSERT_EQ(d.onAir(), "cam2");
  t = run(d, t, 30, {view("cam1", false, 0.1), view("cam2", false, 0.2)});
  EXPECT_EQ(d.onAir(), "cam1");
  EXPECT_NE(d.cuts().back().reason.find("nobody tracks"), std::string::npos);
}

TEST(Director, OfflineOnAirCameraIsReplacedAtOnce) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t =
      run(d, 0, 10, {view("cam1", false, 0.1), view("cam2", true, 0.9), view("cam3", true, 0.5)});
  ASSERT_EQ(d.onAir(), "cam2");
  // Missing from the views = offline; no picture, so this ignores the minimum shot.
  d.update(t, {view("cam1", false, 0.1), view("cam3", true, 0.5)});
  EXPECT_EQ(d.onAir(), "cam3");
  EXPECT_NE(d.cuts().back().reason.find("offline"), std::string::npos);
}

TEST(Director, UnknownWideCameraFallsBackToFirst) {
  DirectorParams p = params();
  p.wide_camera = "nope";
  Director d(p, {"a", "b"});
  EXPECT_EQ(d.wideCamera(), "a");
  d.update(0, {view("a", false, 0), view("b", false, 0)});
  EXPECT_EQ(d.onAir(), "a");
}

TEST(Director, IgnoresCamerasNotInTheRoom) {
  Director d(params(), {"cam1", "cam2"});
  d.update(0, {view("cam1", false, 0), view("intruder", true, 1.0)});
  EXPECT_EQ(d.onAir(), "cam1");
}

TEST(Director, FirstShotAvoidsAnOfflineWideCamera) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  d.update(0, {view("cam2", false, 0.2), view("cam3", false, 0.1)});  // cam1 (wide) offline
  EXPECT_EQ(d.onAir(), "cam2");
}

// When the on-air camera fades and two challengers beat it, the programme waits the few
// frames until the better one has held its lead, rather than cutting to the lesser one and
// being stuck there for the minimum shot length.
TEST(Director, WaitsForTheBetterChallengerInsteadOfCuttingTwice) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t =
      run(d, 0, 90, {view("cam1", true, 0.80), view("cam2", true, 0.90), view("cam3", true, 0.60)});
  ASSERT_EQ(d.onAir(), "cam2");
  // cam2 fades; cam1 beats it first, cam3 (much better) 0.1 s later.
  t = run(d, t, 3, {view("cam1", true, 0.85), view("cam2", true, 0.50), view("cam3", true, 0.60)});
  t = run(d, t, 30, {view("cam1", true, 0.85), view("cam2", true, 0.50), view("cam3", true, 0.97)});
  EXPECT_EQ(d.onAir(), "cam3");
  for (const auto& c : d.cuts()) EXPECT_NE(c.to, "cam1") << c.reason;
}

namespace {
CameraView degraded(const std::string& id, bool tracking, double rho) {
  CameraView v = view(id, tracking, rho);
  v.degraded = true;
  return v;
}
}  // namespace

// A degraded camera's frames reach the programme late or not at all (the fault lab: 1-5 fps
// while the director held a late camera whose rho won). While a healthy camera tracks, the
// degraded one loses its shot as a camera that lost the target does, and cannot win one.
TEST(Director, ADegradedCameraGivesWayToAHealthyOneThatTracks) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  std::int64_t t = run(d, 0, 90, {view("cam2", true, 0.7), view("cam3", true, 0.95)});
  ASSERT_EQ(d.onAir(), "cam3");
  // cam3 becomes degraded, still with the best rho: cam2 takes over after grace and hold.
  const std::int64_t from = t;
  t = run(d, t, 60, {view("cam2", true, 0.7), degraded("cam3", true, 0.95)});
  EXPECT_EQ(d.onAir(), "cam2");
  const auto& cut = d.cuts().back();
  EXPECT_NE(cut.reason.find("cam3 is degraded"), std::string::npos) << cut.reason;
  EXPECT_LE(cut.time_us - from, 500'000 + 400'000 + 2 * kFrameUs);
  // While it stays degraded it does not come back, however far its rho leads.
  t = run(d, t, 150, {view("cam2", true, 0.7), degraded("cam3", true, 0.99)});
  EXPECT_EQ(d.onAir(), "cam2");
  // Its delay hovers about the registry's limit: degraded and online by turns, 2 s each,
  // for 20 s. It counts as degraded throughout (degraded_hold_s): no cut back.
  for (int i = 0; i < 5; ++i) {
    t = run(d, t, 60, {view("cam2", true, 0.7), view("cam3", true, 0.99)});
    t = run(d, t, 60, {view("cam2", true, 0.7), degraded("cam3", true, 0.99)});
  }
  EXPECT_EQ(d.onAir(), "cam2");
  EXPECT_EQ(d.cuts().size(), 2u);
  // Healthy for good: after degraded_hold_s it wins the shot back as any challenger does.
  const std::int64_t healthy = t;
  t = run(d, t, 270, {view("cam2", true, 0.7), view("cam3", true, 0.95)});
  EXPECT_EQ(d.onAir(), "cam2");
  t = run(d, t, 60, {view("cam2", true, 0.7), view("cam3", true, 0.95)});
  EXPECT_EQ(d.onAir(), "cam3");
  EXPECT_GE(d.cuts().back().time_us - healthy, 10'000'000);
}

TEST(Director, DegradedCamerasStillCompeteWhenNoHealthyOneTracks) {
  Director d(params(), {"cam1", "cam2", "cam3"});
  // The first shot: the healthy tracker, though the degraded one's rho is higher.
  auto cut = d.update(
      0, {view("cam1", false, 0.2), view("cam2", true, 0.7), degraded("cam3", true, 0.95)});
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->to, "cam2");
  // cam2 loses the target: the degraded camera that tracks is better than the wide shot.
  std::int64_t t =
      run(d, kFrameUs, 90,
          {view("cam1", false, 0.2), view("cam2", false, 0.3), degraded("cam3", true, 0.95)});
  EXPECT_EQ(d.onAir(), "cam3");
  // All degraded: rho decides, as before.
  t = run(
      d, t, 90,
      {degraded("cam1", false, 0.2), degraded("cam2", true, 0.99), degraded("cam3", true, 0.80)});
  EXPECT_EQ(d.onAir(), "cam2");
}

// A lock must be evidence of a person: the motion cue (MotionEvidence) against a background
// model of the fixed camera. A static look-alike of the target's colours (a chair, a dark
// patch) is let go within evidence_timeout_s; a person who stops moving keeps his evidence
// for a minute; a moving person is preferred over a static look-alike; a camera that moves
// makes the cue unavailable rather than "no evidence". Frames carry their time (10 or 30 fps).
#include <gtest/gtest.h>

#include <optional>

#include "blob_scene.hpp"
#include "roomcast/tracking/motion_evidence.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {

// A body below the head (a dark-blue shirt), so the body box has something to hold.
void drawPerson(cv::Mat& img, const Ellipse& e) {
  cv::rectangle(img,
                cv::Rect(cvRound(e.x - 1.3 * e.hx), cvRound(e.y + e.hy), cvRound(2.6 * e.hx),
                         cvRound(4 * e.hy)),
                cv::Scalar(120, 60, 40), cv::FILLED);
  blob::drawHead(img, e);
}

// The frame of a clip: the background, a static look-alike head (optional) and a person.
cv::Mat frameWith(const cv::Mat& bg, cv::RNG& rng, const std::optional<Ellipse>& person,
                  const std::optional<Ellipse>& still_head = std::nullopt) {
  cv::Mat img = bg.clone();
  if (still_head) blob::drawHead(img, *still_head);
  if (person) drawPerson(img, *person);
  blob::addNoise(img, rng);
  return img;
}

// Walks left to right and back for `walk_frames`, then stands at `stop`.
Ellipse walkThenStop(int i, int walk_frames, const Ellipse& stop) {
  if (i >= walk_frames) return stop;
  const double u = static_cast<double>(walk_frames - i) / walk_frames;  // 1 -> 0
  return {stop.x - 120 * u, stop.y - 10 * std::sin(6.0 * u), stop.hx, stop.hy};
}

}  // namespace

TEST(MotionEvidence, APersonWhoStopsKeepsHisEvidenceWhileFrozenAndLosesItOtherwise) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 3);
  const Ellipse stop{200, 80, 16, 20};
  Tracker::Params p;
  MotionEvidence frozen(p), learning(p);
  cv::RNG rng(5);
  const double dt = 0.1;             // 10 fps
  const int walk = 30, still = 600;  // 3 s walking, 60 s standing
  int frozen_ok = 0, learning_ok = 0;
  for (int i = 0; i < walk + still; ++i) {
    const Ellipse e = walkThenStop(i, walk, stop);
    const cv::Mat img = frameWith(bg, rng, e);
    frozen.update(img, dt, i > 15 ? std::optional<Ellipse>(e) : std::nullopt);
    learning.update(img, dt, std::nullopt);
    if (i < walk) continue;
    ASSERT_TRUE(frozen.available()) << "frame " << i;
    frozen_ok += frozen.evidence(e) >= p.evidence_min_fraction ? 1 : 0;
    learning_ok += learning.evidence(e) >= p.evidence_min_fraction ? 1 : 0;
    // A static spot of the background never has evidence.
    EXPECT_LT(frozen.evidence({60, 180, 16, 20}), 0.02) << "frame " << i;
  }
  EXPECT_EQ(frozen_ok, still);  // the whole minute
  // Without the freeze MOG2 absorbs him within seconds (that is why the tracker freezes).
  EXPECT_LT(learning_ok, still / 4);
}

TEST(MotionEvidence, ACameraThatMovesMakesTheCueUnavailable) {
  const cv::Size size(320, 240);
  const cv::Mat big = blob::background({640, 240}, 4);
  Tracker::Params p;
  MotionEvidence ev(p);
  cv::RNG rng(2);
  int unavailable = 0;
  for (int i = 0; i < 60; ++i) {
    // A still scene for 2 s, then a pan of 4 px per frame.
    const int x = i < 30 ? 0 : 4 * (i - 30);
    cv::Mat img = big(cv::Rect(x, 0, size.width, size.height)).clone();
    blob::addNoise(img, rng);
    ev.update(img, 1.0 / 30, std::nullopt);
    if (i == 29) {
      EXPECT_TRUE(ev.available());
    }
    if (i > 30) unavailable += ev.available() ? 0 : 1;
  }
  EXPECT_GE(unavailable, 27);
  EXPECT_FALSE(ev.available());
}

TEST(MotionEvidence, OffWithWidthZero) {
  Tracker::Params p;
  p.motion_evidence_width_px = 0;
  MotionEvidence ev(p);
  EXPECT_FALSE(ev.enabled());
  ev.update(blob::background({320, 240}, 1), 0.1, std::nullopt);
  EXPECT_FALSE(ev.available());
  EXPECT_EQ(ev.evidence({100, 100, 10, 12}), 0.0);
}

// The tracker started on a static blob that matches the model (a chair, a dark patch of the
// colour of hair and skin): tracking at first, searching once evidence_timeout_s has passed
// after the background model warmed up, and it stays searching.
TEST(MotionEvidenceTracker, AStaticLookAlikeReportsSearchingAfterTheTimeout) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 7);
  const Ellipse chair{110, 150, 18, 23};
  Tracker::Params p;
  auto t = Tracker::create(p, {blob::model("front")});
  ASSERT_TRUE(t->initAround({chair}, 2.0));
  cv::RNG rng(3);
  const double fps = 10;
  bool tracked_at_first = false;
  int tracking_late = 0, late = 0;
  for (int i = 0; i < 60; ++i) {
    const double time = i / fps;
    const TrackResult r = t->update(frameWith(bg, rng, std::nullopt, chair), time);
    ASSERT_TRUE(r.frame_ok);
    if (i == 3) tracked_at_first = r.status == TrackStatus::Tracking;
    const double limit = p.evidence_warmup_s + p.evidence_timeout_s + 0.3;
    if (time > limit) {
      ++late;
      tracking_late += r.status == TrackStatus::Tracking ? 1 : 0;
      EXPECT_TRUE(r.evidence_timed_out) << "frame " << i;
      EXPECT_LT(r.person_evidence, p.evidence_min_fraction);
    }
  }
  EXPECT_TRUE(tracked_at_first);
  EXPECT_GT(late, 30);
  EXPECT_EQ(tracking_late, 0);
}

// The same with the cue off: the old behaviour, tracking the look-alike throughout (so the
// test above measures the cue, not the scene).
TEST(MotionEvidenceTracker, WithoutTheCueTheStaticLookAlikeIsTracked) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 7);
  const Ellipse chair{110, 150, 18, 23};
  Tracker::Params p;
  p.motion_evidence_width_px = 0;
  auto t = Tracker::create(p, {blob::model("front")});
  ASSERT_TRUE(t->initAround({chair}, 2.0));
  cv::RNG rng(3);
  TrackResult r;
  for (int i = 0; i < 60; ++i) r = t->update(frameWith(bg, rng, std::nullopt, chair), i / 10.0);
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  EXPECT_EQ(r.person_evidence, -1.0);
}

// A lecturer walks to the lectern and stands there for a minute (10 fps): tracking
// throughout, on him.
TEST(MotionEvidenceTracker, APersonWhoStopsForAMinuteKeepsTracking) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 7);
  const Ellipse stop{200, 80, 18, 23};
  Tracker::Params p;
  auto t = Tracker::create(p, {blob::model("front")});
  const int walk = 30, still = 600;
  ASSERT_TRUE(t->initAround({walkThenStop(0, walk, stop)}, 2.0));
  cv::RNG rng(8);
  int tracking = 0, on_him = 0;
  double min_evidence = 1;
  for (int i = 0; i < walk + still; ++i) {
    const Ellipse e = walkThenStop(i, walk, stop);
    const TrackResult r = t->update(frameWith(bg, rng, e), i / 10.0);
    ASSERT_TRUE(r.frame_ok);
    if (i < walk) continue;
    tracking += r.status == TrackStatus::Tracking ? 1 : 0;
    on_him += blob::iou(r.estimate.ellipse(), e) > 0.5 ? 1 : 0;
    if (r.person_evidence >= 0) min_evidence = std::min(min_evidence, r.person_evidence);
  }
  EXPECT_EQ(tracking, still);
  EXPECT_GE(on_him, still * 95 / 100);
  EXPECT_GE(min_evidence, p.evidence_min_fraction);
}

// Two heads of the same colours, one static (a look-alike), one on a walking person; a
// whole-image search settles on the walking one.
TEST(MotionEvidenceTracker, AMovingPersonIsPreferredOverAStaticLookAlike) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 7);
  const Ellipse still{80, 70, 18, 23};
  Tracker::Params p;
  int wins = 0, runs = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    p.seed = seed;
    auto t = Tracker::create(p, {blob::model("front")});
    cv::RNG rng(seed);
    int on_person = 0, on_still = 0;
    for (int i = 0; i < 120; ++i) {
      const double u = i / 30.0;
      const Ellipse person{200 + 60 * std::sin(u * 1.5), 100 + 20 * std::sin(u * 2.3), 18, 23};
      const TrackResult r = t->update(frameWith(bg, rng, person, still), u);
      if (i < 90) continue;
      on_person += blob::iou(r.estimate.ellipse(), person) > 0.5 ? 1 : 0;
      on_still += blob::iou(r.estimate.ellipse(), still) > 0.5 ? 1 : 0;
      if (blob::iou(r.estimate.ellipse(), person) > 0.5) {
        EXPECT_EQ(r.status, TrackStatus::Tracking) << "seed " << seed << " frame " << i;
      }
    }
    ++runs;
    wins += on_person >= 27 && on_still == 0 ? 1 : 0;
  }
  EXPECT_EQ(wins, runs);
}

// A hand-held camera pans over a scene while the tracker holds the head: the cue is
// unavailable, not "no evidence", and the lock holds.
TEST(MotionEvidenceTracker, GlobalCameraMotionDoesNotDropTheLock) {
  const cv::Size size(320, 240);
  const cv::Mat big = blob::background({900, 240}, 6);
  Tracker::Params p;
  const int frames = 150;  // 5 s at 30 fps
  auto pan = [](int i) { return 3 * i; };
  // The person stands still in the world: in the image he moves against the pan.
  auto head = [&](int i) { return Ellipse{260.0 - pan(i) + 0.0, 110, 18, 23}; };
  auto t = Tracker::create(p, {blob::model("front")});
  ASSERT_TRUE(t->initAround({head(0)}, 2.0));
  cv::RNG rng(4);
  int tracking = 0, unavailable = 0, counted = 0;
  for (int i = 0; i < frames; ++i) {
    const Ellipse e = head(i);
    if (e.x < 40) break;
    cv::Mat world = big.clone();
    drawPerson(world, {e.x + pan(i), e.y, e.hx, e.hy});
    cv::Mat img = world(cv::Rect(pan(i), 0, size.width, size.height)).clone();
    blob::addNoise(img, rng);
    const TrackResult r = t->update(img, i / 30.0);
    ASSERT_TRUE(r.frame_ok);
    ++counted;
    tracking += r.status == TrackStatus::Tracking && blob::iou(r.estimate.ellipse(), e) > 0.5;
    unavailable += r.person_evidence < 0 ? 1 : 0;
  }
  ASSERT_GT(counted, 60);  // beyond warm-up and timeout
  EXPECT_GE(tracking, counted * 95 / 100);
  EXPECT_GE(unavailable, counted * 9 / 10);
}

// The report carries the evidence for the editor.
TEST(MotionEvidenceTracker, ResultCarriesEvidenceAndItsAge) {
  const cv::Size size(320, 240);
  const cv::Mat bg = blob::background(size, 7);
  Tracker::Params p;
  auto t = Tracker::create(p, {blob::model("front")});
  ASSERT_TRUE(t->initAround({blob::pathAt(0, size)}, 2.0));
  cv::RNG rng(9);
  TrackResult r;
  for (int i = 0; i < 60; ++i) {
    r = t->update(frameWith(bg, rng, blob::pathAt(i, size)), i / 30.0);
    if (i == 0) {
      EXPECT_EQ(r.person_evidence, -1.0);  // warming up
    }
  }
  EXPECT_GE(r.person_evidence, p.evidence_min_fraction);
  EXPECT_LE(r.person_evidence, 1.0);
  EXPECT_EQ(r.evidence_age_s, 0.0);
  EXPECT_FALSE(r.evidence_timed_out);
}

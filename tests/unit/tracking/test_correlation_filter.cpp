// The layout cue: the correlation filter alone (finds a shifted and a growing target, its
// peak-to-sidelobe ratio falls when the target is gone, bad input), and in the tracker
// (correlation_learning_rate): it keeps a head that turned away, whose colours no longer
// match the model, against a patch of the face's colour that colour alone prefers. Also the
// key travels through the room file and TrackerParams.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "blob_scene.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/tracking/correlation_filter.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {

const cv::Size kSize{320, 240};

cv::Rect2d boxOf(const Ellipse& e) {
  return {e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy};
}
cv::Point2d centre(const cv::Rect2d& b) {
  return {b.x + b.width / 2, b.y + b.height / 2};
}

cv::Mat headFrame(const Ellipse& e, cv::RNG& rng, bool back = false, bool head = true) {
  cv::Mat img = blob::background(kSize, 5);
  if (head) blob::drawHead(img, e, back);
  blob::addNoise(img, rng);
  return img;
}

}  // namespace

TEST(CorrelationFilter, FindsAShiftedTarget) {
  cv::RNG rng(1);
  const Ellipse at{150, 120, 18, 23};
  CorrelationFilter cf;
  ASSERT_TRUE(cf.init(headFrame(at, rng), boxOf(at)));
  const Ellipse moved{at.x + 6, at.y - 4, at.hx, at.hy};
  // One detection moves most of the way (the Hann window pulls to the centre); the next frames,
  // as the tracker runs it, settle within half a cell (cells of about 4 px here: the parabola
  // through the peak's neighbours is the sub-cell step).
  cv::Rect2d box = boxOf(at);
  auto d = cf.detect(headFrame(moved, rng), box);
  ASSERT_TRUE(d.ok);
  EXPECT_GT(centre(d.box).x - at.x, 3.0);
  EXPECT_LT(centre(d.box).y - at.y, -2.0);
  for (int i = 0; i < 3; ++i) {
    box = d.box;
    d = cf.detect(headFrame(moved, rng), box);
    ASSERT_TRUE(d.ok);
  }
  EXPECT_NEAR(centre(d.box).x, moved.x, 2.0);
  EXPECT_NEAR(centre(d.box).y, moved.y, 2.0);
  EXPECT_GT(d.psr, 10.0);
}

namespace {

// A head growing 2 % per frame for 12 frames (27 % in all) and moving 1 px per frame right,
// followed by detect() at three scales and learning at the box found (as the tracker does,
// from the detection); the last box.
cv::Rect2d followGrowingHead(std::uint64_t noise_seed, Ellipse& e) {
  cv::RNG rng(noise_seed);
  e = {150, 120, 14, 18};
  CorrelationFilter cf;
  EXPECT_TRUE(cf.init(headFrame(e, rng), boxOf(e)));
  cv::Rect2d box = boxOf(e);
  for (int i = 0; i < 12; ++i) {
    e.hx *= 1.02;
    e.hy *= 1.02;
    e.x += 1;
    const cv::Mat f = headFrame(e, rng);
    const auto d = cf.detect(f, box);
    EXPECT_TRUE(d.ok);
    box = d.box;
    cf.update(f, d);
  }
  return box;
}

}  // namespace

// Over twelve noise draws. The size lags by about one scale step (3 %): 0.914 of the truth's
// width on 11 of these 12 draws, 0.887 on one.
TEST(CorrelationFilter, FollowsAGrowingTarget) {
  int within = 0;
  for (std::uint64_t noise = 1; noise <= 12; ++noise) {
    Ellipse e;
    const cv::Rect2d box = followGrowingHead(noise, e);
    if (std::abs(box.width - 2 * e.hx) <= 0.1 * 2 * e.hx) ++within;
    EXPECT_NEAR(box.width, 2 * e.hx, 0.15 * 2 * e.hx) << "noise " << noise;
    EXPECT_NEAR(centre(box).x, e.x, 2.0) << "noise " << noise;
    EXPECT_NEAR(centre(box).y, e.y, 2.0) << "noise " << noise;
  }
  EXPECT_GE(within, 10) << "of 12 noise draws within 10 % of the width";
}

// update(frame, detection) learns from the window detect() searched; a detection that is not
// the last detect()'s is learned as update(frame, its box): the same filter afterwards.
TEST(CorrelationFilter, LearnsADetectionAsItsBox) {
  cv::RNG rng(6);
  const Ellipse at{150, 120, 18, 23};
  const cv::Mat f0 = headFrame(at, rng);
  const cv::Mat f1 = headFrame({at.x + 1, at.y, at.hx, at.hy}, rng);
  const cv::Mat f2 = headFrame({at.x + 2, at.y + 1, at.hx, at.hy}, rng);
  const cv::Mat f3 = headFrame({at.x + 3, at.y + 1, at.hx, at.hy}, rng);
  CorrelationFilter fresh, reused, stale, by_box;
  for (CorrelationFilter* cf : {&fresh, &reused, &stale, &by_box})
    ASSERT_TRUE(cf->init(f0, boxOf(at)));
  // From the searched window: what learning at the box found gives, up to the resampling.
  const auto d = reused.detect(f1, boxOf(at));
  ASSERT_TRUE(d.ok);
  EXPECT_LT(d.shift, reused.params().reuse_cells);
  reused.update(f1, d);
  fresh.detect(f1, boxOf(at));
  fresh.update(f1, d.box);
  const auto a = reused.detect(f2, d.box), b = fresh.detect(f2, d.box);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR(centre(a.box).x, centre(b.box).x, 0.2);
  EXPECT_NEAR(centre(a.box).y, centre(b.box).y, 0.2);
  EXPECT_NEAR(a.psr, b.psr, 0.05 * b.psr);
  // A detection from before the last detect(): learned at its box, exactly.
  const auto old = stale.detect(f1, boxOf(at));
  stale.detect(f2, old.box);
  stale.update(f1, old);
  by_box.detect(f1, boxOf(at));
  by_box.detect(f2, old.box);
  by_box.update(f1, old.box);
  const auto c = stale.detect(f3, old.box), e = by_box.detect(f3, old.box);
  EXPECT_EQ(c.box, e.box);
  EXPECT_EQ(c.psr, e.psr);
  // A detection from before init() (another grid of cells): learned at its box.
  const auto before = stale.detect(f3, old.box);
  ASSERT_TRUE(stale.init(f0, {100, 80, 60, 70}) && by_box.init(f0, {100, 80, 60, 70}));
  stale.update(f3, before);
  by_box.update(f3, before.box);
  EXPECT_EQ(stale.detect(f0, before.box).box, by_box.detect(f0, before.box).box);
}

TEST(CorrelationFilter, PeakToSidelobeFallsWhenTheTargetIsGone) {
  cv::RNG rng(3);
  const Ellipse e{150, 120, 18, 23};
  CorrelationFilter cf;
  ASSERT_TRUE(cf.init(headFrame(e, rng), boxOf(e)));
  const auto there = cf.detect(headFrame(e, rng), boxOf(e));
  const auto gone = cf.detect(headFrame(e, rng, false, false), boxOf(e));
  ASSERT_TRUE(there.ok && gone.ok);
  EXPECT_GT(there.peak, 2 * gone.peak);
  EXPECT_LT(gone.psr, 0.5 * there.psr);
}

TEST(CorrelationFilter, RejectsBadInput) {
  cv::RNG rng(4);
  const Ellipse e{150, 120, 18, 23};
  const cv::Mat f = headFrame(e, rng);
  CorrelationFilter cf;
  EXPECT_FALSE(cf.init(cv::Mat(), boxOf(e)));
  EXPECT_FALSE(cf.init(f, {10, 10, 1, 1}));
  EXPECT_FALSE(cf.init(f, {std::numeric_limits<double>::quiet_NaN(), 10, 20, 20}));
  EXPECT_FALSE(cf.init(f, {10, 10, std::numeric_limits<double>::infinity(), 20}));
  EXPECT_FALSE(cf.init(f, {10, 10, 1e9, 1e9}));  // the window's pixel grid would overflow
  cv::Mat grey;
  cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
  EXPECT_FALSE(cf.init(grey, boxOf(e)));
  EXPECT_FALSE(cf.ready());
  EXPECT_FALSE(cf.detect(f, boxOf(e)).ok);  // not initialised
  ASSERT_TRUE(cf.init(f, boxOf(e)));
  EXPECT_FALSE(cf.detect(cv::Mat(), boxOf(e)).ok);
  EXPECT_FALSE(cf.detect(f, {0, 0, 0, 5}).ok);
  EXPECT_FALSE(cf.detect(f, {1e12, 0, 36, 46}).ok);
  // A box mostly or wholly outside the frame: borders repeat, no crash, a result.
  EXPECT_TRUE(cf.detect(f, {-30, -30, 36, 46}).ok);
  EXPECT_TRUE(cf.detect(f, {1000, -500, 36, 46}).ok);
  cf.update(f, {1000, -500, 36, 46});
  EXPECT_TRUE(cf.ready());
}

namespace {

// The head moves along blob::pathAt; from frame 20 it has turned away (all hair), and a patch
// of the face's colour stands still beside its path: colour alone prefers the patch.
cv::Mat turnFrame(int i, cv::RNG& rng) {
  cv::Mat img = blob::background(kSize, 5);
  cv::ellipse(img, cv::Point(60, 190), cv::Size(16, 20), 0, 0, 360, cv::Scalar(120, 160, 225),
              cv::FILLED);
  blob::drawHead(img, blob::pathAt(i, kSize), i >= 20);
  blob::addNoise(img, rng);
  return img;
}

// A tracker with the front model enrolled from `first` at the head of blob::pathAt's frame 0,
// started there.
std::unique_ptr<Tracker> startedOnTheHead(const cv::Mat& first, double learning_rate) {
  const Ellipse start = blob::pathAt(0, kSize);
  TargetModel m;
  EXPECT_TRUE(makeTargetModel("front", first, start, {}, m));
  Tracker::Params p;
  p.correlation_learning_rate = learning_rate;
  auto t = Tracker::create(p, {m});
  t->initAround({start}, 1.0);
  return t;
}

// Frames from 30 to 90 where E[S] is within 6 px of the head, with the noise drawn from
// `noise_seed`; `locked`: frames from 30 to 90 the lock held.
int framesOnTurnedHead(double learning_rate, std::uint64_t noise_seed, int* locked = nullptr) {
  cv::RNG rng(noise_seed);
  auto t = startedOnTheHead(turnFrame(0, rng), learning_rate);
  int on = 0;
  if (locked) *locked = 0;
  for (int i = 0; i <= 90; ++i) {
    const auto r = t->update(turnFrame(i, rng));
    const Ellipse truth = blob::pathAt(i, kSize);
    if (i >= 30 && std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y) < 6) ++on;
    if (locked && i >= 30 && r.correlation_locked && r.status == TrackStatus::Tracking) ++*locked;
  }
  return on;
}

}  // namespace

// Over ten noise draws. The lock's psr on the turned head is 6-8, below correlation_learn_psr
// (8), so the filter does not learn the back of the head, and on some draws (4 of these 10)
// the psr falls below correlation_min_psr within 30 frames and the head is lost: a weakness
// (see README: learning from psr 6 or 7 keeps it on every draw, but psr 7 lowered the editor's
// best view by about 0.04). Where the lock holds it keeps the head to the end; without the cue
// the head is never kept.
TEST(LayoutCue, KeepsAHeadThatTurnedAwayAgainstAPatchOfTheFacesColour) {
  int kept = 0;
  for (std::uint64_t noise = 1; noise <= 10; ++noise) {
    int locked = 0;
    const int with = framesOnTurnedHead(0.02, noise, &locked);
    const int without = framesOnTurnedHead(0.0, noise);
    EXPECT_LT(without, 40) << "of 61, noise " << noise;
    if (locked == 61) {
      ++kept;
      EXPECT_GE(with, 55) << "of 61, noise " << noise;
    }
  }
  EXPECT_GE(kept, 5) << "of 10 noise draws";
}

TEST(LayoutCue, OnByDefaultAndNeverLocksWhenOff) {
  EXPECT_GT(Tracker::Params{}.correlation_learning_rate, 0.0);
  EXPECT_EQ(roomcast::TrackerSection{}.correlation_learning_rate,
            Tracker::Params{}.correlation_learning_rate);
  cv::RNG rng(8);
  const Ellipse start = blob::pathAt(0, kSize);
  TargetModel m;
  ASSERT_TRUE(makeTargetModel("front", turnFrame(0, rng), start, {}, m));
  Tracker::Params off;
  off.correlation_learning_rate = 0;
  auto t = Tracker::create(off, {m});
  t->initAround({start}, 1.0);
  for (int i = 0; i < 10; ++i) {
    const auto r = t->update(turnFrame(i, rng));
    EXPECT_FALSE(r.correlation_locked);
    EXPECT_EQ(r.correlation_psr, 0.0);
  }
}

namespace {

// A head along blob::pathAt seen from the side from frame 10 on: the face a narrow ellipse at
// one edge of the hair.
cv::Mat sideFrame(int i, cv::RNG& rng) {
  cv::Mat img = blob::background(kSize, 5);
  const Ellipse e = blob::pathAt(i, kSize);
  if (i < 10) {
    blob::drawHead(img, e);
  } else {
    blob::drawHead(img, e, true);
    cv::ellipse(img, cv::Point(cvRound(e.x + 0.65 * e.hx), cvRound(e.y + 0.25 * e.hy)),
                cv::Size(cvRound(0.3 * e.hx), cvRound(0.6 * e.hy)), 0, 0, 360,
                cv::Scalar(120, 160, 225), cv::FILLED);
  }
  blob::addNoise(img, rng);
  return img;
}

// Mean front rho over frames 30-80, from the start on the frontal head.
double frontRhoOfTheSideView(double learning_rate) {
  cv::RNG rng(5);
  auto t = startedOnTheHead(sideFrame(0, rng), learning_rate);
  double sum = 0;
  int n = 0;
  for (int i = 0; i <= 80; ++i) {
    const auto r = t->update(sideFrame(i, rng));
    if (i < 30) continue;
    EXPECT_EQ(r.correlation_locked, learning_rate > 0) << "frame " << i;
    sum += r.scores[0].rho;
    ++n;
  }
  return sum / n;
}

}  // namespace

// The editor ranks cameras by front rho within a few hundredths: a lock must not raise the rho
// of a head seen from the side (the samples it does not draw keep the colour filter's ring
// terms, so they do not shrink onto the visible part of the face).
TEST(LayoutCue, DoesNotRaiseTheFrontRhoOfAHeadSeenFromTheSide) {
  const double off = frontRhoOfTheSideView(0.0);
  const double on = frontRhoOfTheSideView(0.02);
  EXPECT_LT(off, 0.98);  // the side view is not the front
  // Noise seeds 1-8: on - off within +-0.004; without the ring terms while locked +0.019
  // to +0.025.
  EXPECT_LT(on, off + 0.012) << "cue off " << off;
}

TEST(LayoutCue, KeyTravelsThroughTheRoomFileAndTrackerParams) {
  const std::string yaml = "cameras:\n  - id: a\ntracker:\n  correlation_learning_rate: 0.03\n";
  const Tracker::Params p = paramsFromSection(roomcast::parseRoomConfig(yaml, "room.yaml").tracker);
  EXPECT_FLOAT_EQ(static_cast<float>(p.correlation_learning_rate), 0.03f);
  EXPECT_FLOAT_EQ(static_cast<float>(paramsFromProto(toProto(p)).correlation_learning_rate), 0.03f);
  EXPECT_EQ(paramsFromProto(roomcast::v1::TrackerParams{}).correlation_learning_rate,
            Tracker::Params{}.correlation_learning_rate);  // an editor that does not send it
  try {
    roomcast::parseRoomConfig("cameras:\n  - id: a\ntracker:\n  correlation_learning_rate: 2\n",
                              "room.yaml");
    FAIL() << "accepted correlation_learning_rate 2";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("room.yaml:4: tracker.correlation_learning_rate"),
              std::string::npos)
        << e.what();
  }
  Tracker::Params bad;
  bad.correlation_learning_rate = -1;
  EXPECT_NE(Tracker::validate(bad, {}).find("correlation_learning_rate"), std::string::npos);
}

TEST(LayoutCue, DoesNotLockOnALookAlikeFarFromWhereTheTargetWasLost) {
  // The head stands at `at`, is hidden from frame 10 to 60, and a second head of the same
  // colours stands 200 px away all along: colour takes it while the head is hidden; the lock
  // may not (it could not have walked there in the time).
  const Ellipse at{70, 120, 18, 23}, other{270, 120, 18, 23};
  auto make = [&](int i, cv::RNG& rng) {
    cv::Mat img = blob::background(kSize, 5);
    blob::drawHead(img, other);
    if (i < 10 || i >= 60) blob::drawHead(img, at);
    blob::addNoise(img, rng);
    return img;
  };
  cv::RNG rng(9);
  TargetModel m;
  ASSERT_TRUE(makeTargetModel("front", make(0, rng), at, {}, m));
  Tracker::Params p;
  p.correlation_learning_rate = 0.02;
  auto t = Tracker::create(p, {m});
  t->initAround({at}, 1.0);
  int locked_on_other = 0, hidden_locked = 0;
  for (int i = 0; i < 60; ++i) {
    const auto r = t->update(make(i, rng));
    if (i < 8) {
      EXPECT_TRUE(r.correlation_locked) << "frame " << i;
    }
    if (i >= 15 && r.correlation_locked) ++hidden_locked;
    if (r.correlation_locked && std::abs(r.estimate.x - other.x) < 20) ++locked_on_other;
  }
  EXPECT_EQ(locked_on_other, 0);
  EXPECT_EQ(hidden_locked, 0);
}

// Two heads of the same colours; the tracker was started on the wrong one. The editor's hint
// at the other (its cameras agree on it) releases the lock, and the filter follows the hint
// and locks there; a hint that agrees with the lock leaves it.
TEST(LayoutCue, AHintThatDisagreesReleasesTheLock) {
  const Ellipse target{70, 120, 18, 23}, wrong{250, 120, 18, 23};
  auto make = [&](cv::RNG& rng) {
    cv::Mat img = blob::background(kSize, 5);
    blob::drawHead(img, target);
    blob::drawHead(img, wrong);
    blob::addNoise(img, rng);
    return img;
  };
  cv::RNG rng(4);
  TargetModel m;
  ASSERT_TRUE(makeTargetModel("front", make(rng), target, {}, m));
  Tracker::Params p;
  p.correlation_learning_rate = 0.02;
  auto t = Tracker::create(p, {m});
  t->initAround({wrong}, 1.0);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(t->update(make(rng)).correlation_locked);
  // Agrees: through the locked head.
  ASSERT_TRUE(t->hintPoint({wrong.x + 3, wrong.y}, cv::Matx22d(25, 0, 0, 25), 0.8, {18, 23}));
  TrackResult r = t->update(make(rng));
  EXPECT_TRUE(r.hint_applied);
  EXPECT_TRUE(r.correlation_locked);
  EXPECT_NEAR(r.estimate.x, wrong.x, 5.0);
  // Disagrees: the editor says the target is at the other head, as it does while its cameras
  // disagree with this one (hint_rate_hz 10, about every 2nd frame, with 0.7 of the samples).
  ASSERT_TRUE(t->hintPoint({target.x + 3, target.y - 2}, cv::Matx22d(25, 0, 0, 25), 0.7, {18, 23}));
  r = t->update(make(rng));
  EXPECT_TRUE(r.hint_applied);
  EXPECT_FALSE(r.correlation_locked);
  for (int i = 1; i < 20; ++i) {
    if (i % 2 == 0 && (!r.correlation_locked || std::abs(r.estimate.x - target.x) > 20))
      t->hintPoint({target.x + 3, target.y - 2}, cv::Matx22d(25, 0, 0, 25), 0.7, {18, 23});
    r = t->update(make(rng));
  }
  EXPECT_TRUE(r.correlation_locked);
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  EXPECT_NEAR(r.estimate.x, target.x, 5.0);
  EXPECT_NEAR(r.estimate.y, target.y, 5.0);
}

// A start that does not look like the target (the background) is not locked: the lock would
// hold it and report tracking. Nor is anything locked with the template cue on.
TEST(LayoutCue, NoLockOnAStartOffTheTargetNorWithTheTemplateCue) {
  blob::Scene scene;
  Tracker::Params p;
  p.correlation_learning_rate = 0.02;
  auto t = Tracker::create(p, {blob::model("front")});
  t->initAround({{30, 30, 18, 23}}, 2.0);
  for (int i = 0; i < 5; ++i) {  // the head away: only the start could be locked
    const TrackResult r = t->update(scene.frame(i, false));
    EXPECT_FALSE(r.correlation_locked) << i;
    EXPECT_NE(r.status, TrackStatus::Tracking) << i;
  }
  t->initAround({blob::pathAt(5, scene.size)}, 2.0);
  EXPECT_TRUE(t->update(scene.frame(5)).correlation_locked);  // on the head it does

  Tracker::Params with_template = p;
  with_template.template_weight = 1.0;
  auto u = Tracker::create(with_template, {blob::model("front")});
  u->initAround({blob::pathAt(0, scene.size)}, 2.0);
  for (int i = 0; i < 5; ++i) {
    const TrackResult r = u->update(scene.frame(i));
    EXPECT_EQ(r.status, TrackStatus::Tracking);
    EXPECT_FALSE(r.correlation_locked) << i;
  }
}

namespace {

// A head stands still; a board hides it from frame 10 and slides off it from frame 40 (2 px per
// frame: the head is wholly visible again from frame 58). The lock lets go while it is hidden
// and locks again on its visible part. Returns the estimate at frame 90 (the lock's box when
// it holds) and in `locked` whether the lock held there.
Ellipse afterComingOut(const Ellipse& head, int resize_frames, std::uint64_t noise_seed,
                       bool* locked) {
  auto make = [&](int i, cv::RNG& rng) {
    cv::Mat img = blob::background(kSize, 5);
    blob::drawHead(img, head);
    if (i >= 10) {
      const int left = i < 40 ? 125 : 125 + 2 * (i - 40);
      cv::rectangle(img, cv::Rect(left, 80, 80, 80), cv::Scalar(95, 110, 105), cv::FILLED);
    }
    blob::addNoise(img, rng);
    return img;
  };
  cv::RNG rng(noise_seed);
  TargetModel m;
  EXPECT_TRUE(makeTargetModel("front", make(0, rng), head, {}, m));
  Tracker::Params p;
  p.correlation_resize_frames = resize_frames;
  // A static head from the first frame is background to the motion evidence cue (a chair
  // would be): this tests the other cues alone, so that one is off.
  p.motion_evidence_width_px = 0;
  p.seed = noise_seed;
  auto t = Tracker::create(p, {m});
  t->initAround({head}, 1.0);
  TrackResult r;
  for (int i = 0; i <= 90; ++i) r = t->update(make(i, rng));
  *locked = r.correlation_locked;
  return r.estimate.ellipse();
}

}  // namespace

// The relock starts on the half of the head that is out; the scale search hardly grows it
// (its steps are 3 %, and the peaks hardly tell them apart), so without the young lock's
// resize the box stays at 0.69-0.77 of the head's size (noise draws 1-6), as on classroom
// seeds 4 and 7 (see README). With it, 0.92-0.98.
TEST(LayoutCue, AYoungLockTakesTheSizeOfAHeadThatCameOutFromBehindAnOccluder) {
  const Ellipse head{150, 120, 18, 23};
  auto size = [&](const Ellipse& e) { return std::sqrt(e.hx * e.hy / (head.hx * head.hy)); };
  for (std::uint64_t noise = 1; noise <= 6; ++noise) {
    bool locked = false;
    const Ellipse e =
        afterComingOut(head, Tracker::Params{}.correlation_resize_frames, noise, &locked);
    EXPECT_TRUE(locked) << "noise " << noise;
    EXPECT_GT(size(e), 0.88) << "noise " << noise;
    EXPECT_LT(size(e), 1.12) << "noise " << noise;
    EXPECT_LT(std::hypot(e.x - head.x, e.y - head.y), 4.0) << "noise " << noise;
  }
  for (std::uint64_t noise = 1; noise <= 2; ++noise) {  // the case is the one it mends
    bool locked = false;
    const Ellipse e = afterComingOut(head, 0, noise, &locked);
    EXPECT_TRUE(locked) << "noise " << noise;
    EXPECT_LT(size(e), 0.85) << "noise " << noise;
  }
}

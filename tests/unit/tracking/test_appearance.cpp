// Appearance condition, kick-off fraction and the searching / tracking / lost statuses.
#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

TEST(Appearance, SearchesWhileTheTargetIsAbsentThenTracksThenLosesAndReacquires) {
  blob::Scene scene;
  auto tracker = Tracker::create({}, {blob::model("front")});
  // Start-up frames without the target: the background sets mu + 2 sigma, nothing is found.
  for (int i = 0; i < 10; ++i) {
    const TrackResult r = tracker->update(scene.frame(i, false));
    EXPECT_EQ(r.status, TrackStatus::Searching) << "frame " << i;
    EXPECT_LT(r.found_fraction, 0.1);
    EXPECT_GE(r.threshold, 0.5);  // appearance_min_rho
    EXPECT_LT(r.threshold, 1.0);
  }
  // The head appears: found within a few frames.
  int found_at = -1;
  for (int i = 10; i < 40 && found_at < 0; ++i)
    if (tracker->update(scene.frame(i)).status == TrackStatus::Tracking) found_at = i;
  ASSERT_GE(found_at, 0);
  EXPECT_LT(found_at - 10, 15);
  for (int i = found_at + 1; i < 50; ++i) tracker->update(scene.frame(i));
  EXPECT_EQ(tracker->status(), TrackStatus::Tracking);
  // It disappears: lost (not searching: it was found before).
  TrackResult r;
  for (int i = 50; i < 55; ++i) r = tracker->update(scene.frame(i, false));
  EXPECT_EQ(r.status, TrackStatus::Lost);
  EXPECT_LT(r.found_fraction, 0.1);
  // It comes back: tracking again within 10 frames, on the head.
  int back_at = -1;
  for (int i = 55; i < 80 && back_at < 0; ++i) {
    r = tracker->update(scene.frame(i));
    if (r.status == TrackStatus::Tracking) back_at = i;
  }
  ASSERT_GE(back_at, 0);
  EXPECT_LE(back_at - 55, 10);
  for (int i = back_at + 1; i < back_at + 6; ++i) r = tracker->update(scene.frame(i));
  const Ellipse truth = blob::pathAt(back_at + 5, scene.size);
  EXPECT_LT(std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y), 8.0);
}

TEST(Appearance, KickoffFractionDecidesWhenTheTargetIsFound) {
  blob::Scene scene;
  // b = 1: every sample would have to meet the condition, which a spread cloud never does.
  Tracker::Params strict;
  strict.kickoff_fraction = 1.0;
  auto never = Tracker::create(strict, {blob::model("front")});
  auto normal = Tracker::create({}, {blob::model("front")});
  never->initAround({blob::pathAt(0, scene.size)}, 30.0);
  normal->initAround({blob::pathAt(0, scene.size)}, 30.0);
  const TrackResult rs = never->update(scene.frame(0));
  const TrackResult rn = normal->update(scene.frame(0));
  EXPECT_EQ(rs.status, TrackStatus::Searching);
  EXPECT_EQ(rn.status, TrackStatus::Tracking);
  // Same seed, same samples: only b differs.
  EXPECT_DOUBLE_EQ(rs.found_fraction, rn.found_fraction);
  EXPECT_GE(rn.found_fraction, 0.1);
  EXPECT_LT(rs.found_fraction, 1.0);
}

TEST(Appearance, ThresholdIsMuPlusKSigmaOfTheBackground) {
  blob::Scene scene;
  Tracker::Params p;
  p.appearance_min_rho = 0.0;  // the paper's condition alone
  auto k2 = Tracker::create(p, {blob::model("front")});
  p.appearance_k_sigma = 4.0;
  auto k4 = Tracker::create(p, {blob::model("front")});
  const cv::Mat frame = scene.frame(0, false);
  const TrackResult r2 = k2->update(frame), r4 = k4->update(frame);
  EXPECT_GT(r2.threshold, 0.0);
  // Same background, same mu and sigma > 0: mu + 4 sigma > mu + 2 sigma, and the gap
  // (2 sigma) is below the threshold itself since mu >= 0.
  EXPECT_GT(r4.threshold, r2.threshold);
  EXPECT_LT(r4.threshold - r2.threshold, r2.threshold + 1e-12);
  EXPECT_LT(r2.threshold, 0.5);  // this background is unlike the head
}

TEST(Appearance, ResetStartsSearchingAgain) {
  blob::Scene scene;
  auto tracker = Tracker::create({}, {blob::model("front")});
  tracker->initAround({blob::pathAt(0, scene.size)}, 2.0);
  EXPECT_EQ(tracker->update(scene.frame(0)).status, TrackStatus::Tracking);
  tracker->reset();
  EXPECT_EQ(tracker->status(), TrackStatus::Searching);
  const TrackResult r = tracker->update(scene.frame(1, false));
  EXPECT_EQ(r.status, TrackStatus::Searching);
}

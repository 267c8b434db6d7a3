// The filter follows a moving head on a textured background, from a known start and from
// a whole-image search, and reports what the worker needs.
#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {
std::unique_ptr<Tracker> makeTracker(Tracker::Params p = {}) {
  return Tracker::create(p, {blob::model("front")});
}
}  // namespace

TEST(ParticleFilter, FollowsAMovingHeadFromAKnownStart) {
  blob::Scene scene;
  auto tracker = makeTracker();
  ASSERT_TRUE(tracker->initAround({blob::pathAt(0, scene.size)}, 2.0));
  int good = 0;
  double err_sum = 0;
  const int frames = 90;
  for (int i = 0; i < frames; ++i) {
    const TrackResult r = tracker->update(scene.frame(i));
    ASSERT_TRUE(r.frame_ok);
    const Ellipse truth = blob::pathAt(i, scene.size);
    err_sum += std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y);
    if (blob::iou(r.estimate.ellipse(), truth) > 0.5 && r.status == TrackStatus::Tracking) ++good;
  }
  EXPECT_GE(good, frames * 9 / 10);
  EXPECT_LT(err_sum / frames, 5.0);
}

TEST(ParticleFilter, FindsTheHeadFromAWholeImageSearch) {
  blob::Scene scene;
  auto tracker = makeTracker();
  int first_tracking = -1;
  for (int i = 0; i < 60; ++i) {
    const TrackResult r = tracker->update(scene.frame(i));
    if (r.status == TrackStatus::Tracking && first_tracking < 0) first_tracking = i;
    if (i == 59) {
      const Ellipse truth = blob::pathAt(i, scene.size);
      EXPECT_LT(std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y), 8.0);
    }
  }
  EXPECT_GE(first_tracking, 0);
  EXPECT_LT(first_tracking, 20);
}

TEST(ParticleFilter, ReportsEstimateHypothesesScoresAndWeights) {
  blob::Scene scene;
  Tracker::Params p;
  p.num_particles = 150;
  auto tracker = makeTracker(p);
  tracker->initAround({blob::pathAt(0, scene.size)}, 2.0);
  TrackResult r;
  for (int i = 0; i < 10; ++i) r = tracker->update(scene.frame(i));
  EXPECT_EQ(r.frame_index, 9);
  ASSERT_EQ(r.scores.size(), 1u);
  EXPECT_EQ(r.best_view, "front");
  EXPECT_EQ(r.best_model, 0);
  EXPECT_GT(r.scores[0].rho, r.threshold);
  EXPECT_GT(r.found_fraction, 0.1);
  EXPECT_LE(r.found_fraction, 1.0);
  ASSERT_FALSE(r.hypotheses.empty());
  EXPECT_LE(r.hypotheses.size(), 5u);
  for (std::size_t i = 1; i < r.hypotheses.size(); ++i)
    EXPECT_GE(r.hypotheses[i - 1].weight, r.hypotheses[i].weight);
  const Ellipse truth = blob::pathAt(9, scene.size);
  EXPECT_LT(std::hypot(r.hypotheses[0].x - truth.x, r.hypotheses[0].y - truth.y), 6.0);
  EXPECT_GT(r.hypotheses[0].weight, 0.5);
  EXPECT_EQ(tracker->particles().size(), 150u);
  double sum = 0;
  for (double w : tracker->weights()) sum += w;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_GT(r.update_ms, 0.0);
}

TEST(ParticleFilter, SameSeedSameResult) {
  blob::Scene a, b;
  auto ta = makeTracker(), tb = makeTracker();
  TrackResult ra, rb;
  for (int i = 0; i < 15; ++i) {
    ra = ta->update(a.frame(i));
    rb = tb->update(b.frame(i));
  }
  EXPECT_DOUBLE_EQ(ra.estimate.x, rb.estimate.x);
  EXPECT_DOUBLE_EQ(ra.estimate.hy, rb.estimate.hy);
}

// A head whose long hair falls below the face (OTB Girl): the enrolled ellipse's ring holds
// hair of the target's own colours. Charging that ring in full made every larger ellipse,
// whose ring is wall, win, and the box grew onto the shoulders. After initAround() only ring
// rho above the enrolled ellipse's own costs, so the box keeps its size.
TEST(ParticleFilter, KeepsTheSizeOfAHeadWithLongHairFromAKnownStart) {
  const cv::Size size(320, 240);
  const cv::Mat bg(size, CV_8UC3, cv::Scalar(150, 140, 130));  // a plain wall
  auto frameAt = [&](int i, cv::RNG& rng) {
    cv::Mat img = bg.clone();
    const double x = 160 + 40 * std::sin(i / 20.0);
    // Hair: the whole head and a curtain down to the shoulders, then the face.
    cv::ellipse(img, cv::Point(cvRound(x), 120), cv::Size(20, 26), 0, 0, 360,
                cv::Scalar(30, 40, 70), cv::FILLED);
    cv::rectangle(img, cv::Rect(cvRound(x) - 26, 120, 52, 50), cv::Scalar(30, 40, 70), cv::FILLED);
    cv::ellipse(img, cv::Point(cvRound(x), 126), cv::Size(14, 18), 0, 0, 360,
                cv::Scalar(120, 160, 225), cv::FILLED);
    blob::addNoise(img, rng);
    return std::make_pair(img, Ellipse{x, 120, 20, 26});
  };
  cv::RNG rng(5);
  auto [first, head] = frameAt(0, rng);
  TargetModel m;
  ASSERT_TRUE(makeTargetModel("front", first, head, {}, m));
  auto tracker = Tracker::create({}, {m});
  ASSERT_TRUE(tracker->initAround({head}, 1.0));
  int fitted = 0;
  const int frames = 120;
  for (int i = 0; i < frames; ++i) {
    auto [img, truth] = frameAt(i, rng);
    const TrackResult r = tracker->update(img);
    if (blob::iou(r.estimate.ellipse(), truth) > 0.6) ++fitted;
  }
  EXPECT_GE(fitted, frames * 8 / 10);
}

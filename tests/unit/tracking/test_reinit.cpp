// Re-initialisation hints: epipolar line and point with covariance; NaN and bad input
// rejected; a hint brings a lost tracker back to the target.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(Reinit, RejectsNaNAndMalformedHints) {
  auto t = Tracker::create({}, {blob::model("front")});
  EXPECT_FALSE(t->hintLine(kNaN, 1, 0, 5, 0.3));
  EXPECT_FALSE(t->hintLine(1, kInf, 0, 5, 0.3));
  EXPECT_FALSE(t->hintLine(1, 0, kNaN, 5, 0.3));
  EXPECT_FALSE(t->hintLine(1, 0, -10, kNaN, 0.3));
  EXPECT_FALSE(t->hintLine(0, 0, 5, 5, 0.3));     // not a line
  EXPECT_FALSE(t->hintLine(1, 0, -10, -1, 0.3));  // negative sigma
  EXPECT_FALSE(t->hintLine(1, 0, -10, 5, 0.0));   // fraction outside (0, 1]
  EXPECT_FALSE(t->hintLine(1, 0, -10, 5, 1.5));
  EXPECT_FALSE(t->hintLine(1, 0, -10, 5, kNaN));
  EXPECT_FALSE(t->hintLine(1, 0, -10, 5, 0.3, {kNaN, 10}));
  EXPECT_FALSE(t->hintPoint({kNaN, 10}, cv::Matx22d::eye(), 0.3));
  EXPECT_FALSE(t->hintPoint({10, 10}, cv::Matx22d(kNaN, 0, 0, 1), 0.3));
  EXPECT_FALSE(t->hintPoint({10, 10}, cv::Matx22d(-1, 0, 0, 1), 0.3));  // not PSD
  EXPECT_FALSE(t->hintPoint({10, 10}, cv::Matx22d(1, 5, 5, 1), 0.3));   // not PSD
  EXPECT_TRUE(t->hintPoint({10, 10}, cv::Matx22d(4, 1, 1, 9), 0.3));
  EXPECT_TRUE(t->hintLine(3, 4, -100, 5, 1.0));
  EXPECT_FALSE(t->initAround({{10, 10, kNaN, 5}}, 2.0));
  EXPECT_FALSE(t->initAround({}, 2.0));
}

TEST(Reinit, LineHintPlacesTheFractionOnTheLineAndKeepsTheRest) {
  blob::Scene scene;
  Tracker::Params p;
  p.search_fraction = 0.0;  // only the hint moves samples
  auto t = Tracker::create(p, {blob::model("front")});
  t->initAround({blob::pathAt(0, scene.size)}, 2.0);
  cv::Mat frame = scene.frame(0);
  t->update(frame);
  // Vertical line x = 40, far from the head (at x = 160).
  ASSERT_TRUE(t->hintLine(1, 0, -40, 1.0, 0.3));
  // Measure where the samples are right after the hint by a frame with the same content:
  // the hinted ones are re-weighted but not yet resampled.
  const TrackResult r = t->update(frame);
  EXPECT_TRUE(r.hint_applied);
  int near_line = 0;
  for (const auto& s : t->particles()) near_line += std::abs(s.x - 40) < 5 ? 1 : 0;
  EXPECT_GT(near_line, 200 * 0.2);
  EXPECT_LT(near_line, 200 * 0.32);
  // The rest kept tracking: the estimate stays on the head.
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  const Ellipse truth = blob::pathAt(0, scene.size);
  EXPECT_LT(std::abs(r.estimate.x - truth.x), 6.0);
  // A line that misses the image is not applied.
  ASSERT_TRUE(t->hintLine(1, 0, 5000, 1.0, 0.3));
  EXPECT_FALSE(t->update(frame).hint_applied);
  EXPECT_FALSE(t->update(frame).hint_applied);  // hints are used once
}

TEST(Reinit, PointHintBringsALostTrackerBackToTheTarget) {
  blob::Scene scene;
  Tracker::Params p;
  p.search_fraction = 0.0;  // no self-search: only the hint can find it again
  auto t = Tracker::create(p, {blob::model("front")});
  // Start on a wrong place far from the head and let it settle on the background.
  t->initAround({{30, 30, 18, 23}}, 2.0);
  for (int i = 0; i < 5; ++i) t->update(scene.frame(i));
  ASSERT_NE(t->status(), TrackStatus::Tracking);
  const Ellipse truth = blob::pathAt(5, scene.size);
  ASSERT_TRUE(t->hintPoint({truth.x + 4, truth.y - 3}, cv::Matx22d(25, 0, 0, 25), 0.5, {18, 23}));
  TrackResult r = t->update(scene.frame(5));
  EXPECT_TRUE(r.hint_applied);
  for (int i = 6; i < 10; ++i) r = t->update(scene.frame(i));
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  const Ellipse now = blob::pathAt(9, scene.size);
  EXPECT_LT(std::hypot(r.estimate.x - now.x, r.estimate.y - now.y), 6.0);
}

TEST(Reinit, EpipolarLineThroughTheHeadFindsIt) {
  blob::Scene scene;
  Tracker::Params p;
  p.search_fraction = 0.0;
  auto t = Tracker::create(p, {blob::model("front")});
  t->initAround({{30, 30, 18, 23}}, 2.0);
  for (int i = 0; i < 5; ++i) t->update(scene.frame(i));
  ASSERT_NE(t->status(), TrackStatus::Tracking);
  TrackResult r;
  for (int i = 5; i < 12; ++i) {
    const Ellipse truth = blob::pathAt(i, scene.size);
    // A slanted line through the head's centre: a x + b y + c = 0.
    const double a = 0.6, b = 0.8, c = -(a * truth.x + b * truth.y);
    ASSERT_TRUE(t->hintLine(a, b, c, 4.0, 0.3, {18, 23}));
    r = t->update(scene.frame(i));
  }
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  const Ellipse truth = blob::pathAt(11, scene.size);
  EXPECT_LT(std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y), 8.0);
}

// A filter that settled on a look-alike (a head whose face is a little off colour) while the
// target was hidden moves to the target within a few frames of its appearance, from its
// own search samples: the colour proposal puts them on head-coloured blobs, where uniform
// samples would rarely land on a small head in a large frame.
TEST(Reinit, SearchWhileTrackingMovesFromALookAlikeToTheTarget) {
  const cv::Size size(640, 480);
  const cv::Mat bg = blob::background(size, 5);
  const Ellipse decoy{150, 300, 12, 15};
  const Ellipse target{470, 180, 12, 15};
  auto frameWith = [&](bool with_target, cv::RNG& rng) {
    cv::Mat img = bg.clone();
    // The look-alike: hair as the target's, the face a little redder.
    cv::ellipse(img, cv::Point(150, 300), cv::Size(12, 15), 0, 0, 360, cv::Scalar(30, 40, 70),
                cv::FILLED);
    cv::ellipse(img, cv::Point(150, 303), cv::Size(9, 11), 0, 0, 360, cv::Scalar(110, 140, 235),
                cv::FILLED);
    if (with_target) blob::drawHead(img, target);
    blob::addNoise(img, rng);
    return img;
  };
  cv::Mat enrol = bg.clone();
  blob::drawHead(enrol, target);
  cv::RNG enrol_rng(3);
  blob::addNoise(enrol, enrol_rng);
  roomcast::tracking::TargetModel model;
  ASSERT_TRUE(roomcast::tracking::makeTargetModel("front", enrol, target, {}, model));

  auto run = [&](double proposal,
                 double tracking_search = Tracker::Params{}.tracking_search_fraction,
                 std::uint64_t seed = Tracker::Params{}.seed) {
    Tracker::Params p;
    p.search_proposal_fraction = proposal;
    p.tracking_search_fraction = tracking_search;
    p.seed = seed;
    auto t = Tracker::create(p, {model});
    t->initAround({decoy}, 1.0);
    cv::RNG rng(17);
    for (int i = 0; i < 10; ++i) t->update(frameWith(false, rng));
    EXPECT_EQ(t->status(), TrackStatus::Tracking);  // on the look-alike
    EXPECT_GT(blob::iou(t->update(frameWith(false, rng)).estimate.ellipse(), decoy), 0.5);
    for (int i = 0; i < 15; ++i) {
      const TrackResult r = t->update(frameWith(true, rng));
      if (r.status == TrackStatus::Tracking && blob::iou(r.estimate.ellipse(), target) > 0.5)
        return i + 1;
    }
    return 1000;
  };
  EXPECT_LE(run(0.8), 10);

  // How soon, over several runs: with the default share of search samples while tracking
  // (0.2) the median is a few frames; with 0.05 the target waited for a well-placed sample.
  std::vector<int> fast, slow;
  for (std::uint64_t seed = 1; seed <= 7; ++seed) {
    fast.push_back(run(0.8, 0.2, seed));
    slow.push_back(run(0.8, 0.05, seed));
  }
  std::sort(fast.begin(), fast.end());
  std::sort(slow.begin(), slow.end());
  EXPECT_LE(fast[3], 4);
  EXPECT_LE(fast[3], slow[3]);
  EXPECT_LE(fast.back(), 15);
}

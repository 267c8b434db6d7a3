// The target's background: background-weighted histograms (CBWH, optional) and the surround
// compared with the background (a look-alike inside a larger region of the target's colours
// loses to the target that stands out from its surround).
#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

TEST(BackgroundWeights, ColoursCommonAroundTheTargetCountLess) {
  std::vector<float> o(8, 0.f);
  o[1] = 0.1f;  // rare in the surround
  o[2] = 0.9f;  // common in the surround
  const auto v = backgroundWeights(o, 8, 1.0);
  EXPECT_FLOAT_EQ(v[0], 1.f);  // absent from the surround
  EXPECT_FLOAT_EQ(v[1], 1.f);
  EXPECT_NEAR(v[2], 0.1f / 0.9f, 1e-6);
  const auto half = backgroundWeights(o, 8, 0.5);
  EXPECT_NEAR(half[2], 0.5f + 0.5f * 0.1f / 0.9f, 1e-6);
  EXPECT_EQ(backgroundWeights({}, 8, 1.0), std::vector<float>(8, 1.f));
}

TEST(BackgroundWeights, WeightedRhoIsRhoOfTheReweightedHistograms) {
  // A two-colour ellipse; the model holds those colours and a third one.
  cv::Mat img(40, 40, CV_8UC3, cv::Scalar(200, 30, 30));
  cv::rectangle(img, cv::Rect(0, 20, 40, 20), cv::Scalar(30, 200, 30), cv::FILLED);
  const HistogramLayout layout;
  const Ellipse e{20, 20, 10, 10};
  const auto p = ellipseHistogram(img, e, layout);
  std::vector<float> q(p.size(), 0.f);
  for (std::size_t u = 0; u < p.size(); ++u)
    if (p[u] > 0) q[u] = 0.5f * p[u];
  q[0] = 0.5f;
  std::vector<float> o(p.size(), 0.f);
  for (std::size_t u = 0; u < p.size(); ++u) o[u] = p[u] > 0.3f ? 0.7f : 0.f;
  o[0] = 0.3f;
  const auto v = backgroundWeights(o, layout.size(), 1.0);

  cv::Mat bins;
  BinIndexer(layout).compute(img, bins);
  EllipseHistogram h(layout.size());
  ASSERT_GT(h.compute(bins, e), 0.9);
  const double weighted = h.weightedBhattacharyya(weightedSqrtHistogram(q, v), v);

  auto reweight = [&](std::vector<float> x) {
    double s = 0;
    for (std::size_t u = 0; u < x.size(); ++u) s += (x[u] *= v[u]);
    for (auto& xu : x) xu = static_cast<float>(xu / s);
    return x;
  };
  EXPECT_NEAR(weighted, bhattacharyya(reweight(p), reweight(q)), 1e-4);
  EXPECT_NE(weighted, bhattacharyya(p, q));
}

namespace {

// A target-coloured blob standing alone (the target) and a patch of a larger region of the
// same colours (a look-alike inside a body, a door, a poster), both given to initAround().
struct TwoBlobs {
  cv::Size size{320, 240};
  Ellipse target{230, 120, 14, 18};
  Ellipse patch{90, 120, 14, 18};
  cv::Mat frame(cv::RNG& rng) const {
    cv::Mat img = blob::background(size, 5);
    cv::ellipse(img, cv::Point(cvRound(target.x), cvRound(target.y)), cv::Size(14, 18), 0, 0, 360,
                cv::Scalar(40, 90, 200), cv::FILLED);
    cv::rectangle(img, cv::Rect(40, 50, 100, 140), cv::Scalar(40, 90, 200), cv::FILLED);
    blob::addNoise(img, rng);
    return img;
  }
};

// Samples (of the last update) within the target's half axes.
double weightOnTarget(const Tracker& t, const Ellipse& e) {
  double w = 0;
  for (std::size_t i = 0; i < t.particles().size(); ++i)
    if (std::abs(t.particles()[i].x - e.x) < e.hx && std::abs(t.particles()[i].y - e.y) < e.hy)
      w += t.weights()[i];
  return w;
}

}  // namespace

TEST(SurroundBackground, PrefersTheBlobThatStandsOutFromItsSurround) {
  // Both places are given (two hints, two enrolment guesses): the filter must settle on the
  // blob whose surround is background, not on the patch of the large region. Without the
  // term the surround baseline (the highest ring rho over the given ellipses) is the
  // patch's, and the filter followed the patch.
  const TwoBlobs scene;
  cv::RNG rng(3);
  const cv::Mat first = scene.frame(rng);
  TargetModel m;
  ASSERT_TRUE(makeTargetModel("front", first, scene.target, {}, m));
  auto run = [&](const Tracker::Params& p) {
    cv::RNG noise(3);
    auto t = Tracker::create(p, {m});
    EXPECT_TRUE(t->initAround({scene.target, scene.patch}, 0.0));
    t->update(first);
    TrackResult r;
    for (int i = 0; i < 10; ++i) r = t->update(scene.frame(noise));
    return weightOnTarget(*t, scene.target);
  };
  const Tracker::Params defaults;
  ASSERT_GT(defaults.surround_background_weight, 0.0);
  Tracker::Params off;
  off.surround_background_weight = 0.0;
  const double with = run(defaults), without = run(off);
  std::printf("weight on the target: %.3f with the term, %.3f without\n", with, without);
  EXPECT_GT(with, 0.3);
  EXPECT_LT(without, 0.1);
}

TEST(SurroundBackground, KeepsFollowingAMovingHead) {
  blob::Scene scene;
  auto tracker = Tracker::create({}, {blob::model("front")});
  ASSERT_TRUE(tracker->initAround({blob::pathAt(0, scene.size)}, 2.0));
  int good = 0;
  for (int i = 0; i < 90; ++i) {
    const TrackResult r = tracker->update(scene.frame(i));
    if (blob::iou(r.estimate.ellipse(), blob::pathAt(i, scene.size)) > 0.5 &&
        r.status == TrackStatus::Tracking)
      ++good;
  }
  EXPECT_GE(good, 81);
}

TEST(BackgroundWeighting, FollowsAMovingHeadWhenOn) {
  Tracker::Params p;
  p.background_weighting = 1.0;
  blob::Scene scene;
  auto tracker = Tracker::create(p, {blob::model("front")});
  ASSERT_TRUE(tracker->initAround({blob::pathAt(0, scene.size)}, 2.0));
  int good = 0;
  for (int i = 0; i < 90; ++i) {
    const TrackResult r = tracker->update(scene.frame(i));
    if (blob::iou(r.estimate.ellipse(), blob::pathAt(i, scene.size)) > 0.5) ++good;
  }
  EXPECT_GE(good, 81);
}

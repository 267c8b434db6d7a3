// The tracker's hypotheses: weighted samples grouped into clusters around their heaviest
// samples, heaviest cluster first, with weighted means and summed weights.
#include <gtest/gtest.h>

#include <vector>

#include "roomcast/tracking/sample_clusterer.hpp"

using namespace roomcast::tracking;

namespace {

EllipseState sample(double x, double y, double hx = 10, double hy = 12) {
  EllipseState s;
  s.x = x;
  s.y = y;
  s.hx = hx;
  s.hy = hy;
  return s;
}

}  // namespace

TEST(SampleClusterer, GroupsSamplesAroundTheHeaviestAndOrdersByWeight) {
  // A light group at (200, 50) and a heavier one at (50, 60), interleaved.
  const std::vector<EllipseState> samples = {sample(200, 50), sample(50, 60), sample(204, 52),
                                             sample(54, 58), sample(46, 62, 14, 16)};
  const std::vector<double> weights = {0.15, 0.3, 0.05, 0.2, 0.3};
  SampleClusterer clusterer;
  std::vector<Hypothesis> out;
  clusterer.cluster(samples, weights, 5, out);
  ASSERT_EQ(out.size(), 2u);
  // The heavy group: its seed is the first of the heaviest samples (50, 60).
  EXPECT_NEAR(out[0].weight, 0.8, 1e-12);
  EXPECT_NEAR(out[0].x, (0.3 * 50 + 0.2 * 54 + 0.3 * 46) / 0.8, 1e-9);
  EXPECT_NEAR(out[0].y, (0.3 * 60 + 0.2 * 58 + 0.3 * 62) / 0.8, 1e-9);
  EXPECT_NEAR(out[0].hx, (0.3 * 10 + 0.2 * 10 + 0.3 * 14) / 0.8, 1e-9);
  EXPECT_NEAR(out[0].hy, (0.3 * 12 + 0.2 * 12 + 0.3 * 16) / 0.8, 1e-9);
  EXPECT_NEAR(out[1].weight, 0.2, 1e-12);
  EXPECT_NEAR(out[1].x, (0.15 * 200 + 0.05 * 204) / 0.2, 1e-9);
  for (const Hypothesis& h : out) EXPECT_EQ(h.rho, 0.0);  // the tracker scores them
}

TEST(SampleClusterer, ASampleJoinsOnlyWithinTheSeedsHalfAxes) {
  // 11 px to the right of a seed with hx = 10: a cluster of its own.
  const std::vector<EllipseState> samples = {sample(100, 100), sample(111, 100), sample(109, 111)};
  const std::vector<double> weights = {0.5, 0.3, 0.2};
  SampleClusterer clusterer;
  std::vector<Hypothesis> out;
  clusterer.cluster(samples, weights, 5, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].weight, 0.7, 1e-12);  // (109, 111) is within 10 x 12 of the first seed
  EXPECT_NEAR(out[1].x, 111.0, 1e-12);
}

TEST(SampleClusterer, KeepsAtMostTheRequestedNumberAndDropsEmptyClusters) {
  std::vector<EllipseState> samples;
  std::vector<double> weights;
  for (int i = 0; i < 20; ++i) {
    samples.push_back(sample(30.0 * i, 10));
    weights.push_back(i < 3 ? 0.2 + 0.1 * i : 0.0);
  }
  SampleClusterer clusterer;
  std::vector<Hypothesis> out;
  clusterer.cluster(samples, weights, 5, out);
  // Only the three samples with weight make clusters worth reporting.
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(out[0].x, 60.0, 1e-12);
  EXPECT_NEAR(out[1].x, 30.0, 1e-12);
  EXPECT_NEAR(out[2].x, 0.0, 1e-12);
  clusterer.cluster(samples, weights, 2, out);
  EXPECT_EQ(out.size(), 2u);
  clusterer.cluster(samples, weights, 0, out);
  EXPECT_TRUE(out.empty());
}

TEST(SampleClusterer, StartsNoMoreThanItsClusterLimit) {
  // 20 separate samples of equal weight: kMaxClusters clusters, the rest left out.
  std::vector<EllipseState> samples;
  for (int i = 0; i < 20; ++i) samples.push_back(sample(30.0 * i, 10));
  const std::vector<double> weights(20, 0.05);
  SampleClusterer clusterer;
  std::vector<Hypothesis> out;
  clusterer.cluster(samples, weights, 100, out);
  EXPECT_EQ(out.size(), SampleClusterer::kMaxClusters);
}

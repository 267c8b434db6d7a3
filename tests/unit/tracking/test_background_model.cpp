// What the tracker knows of the background: the appearance thresholds from rho over background
// ellipses, the ring base of a known target, and the surround terms of a sample's score.
#include <gtest/gtest.h>

#include <vector>

#include "blob_scene.hpp"
#include "roomcast/tracking/background_model.hpp"

using namespace roomcast::tracking;

namespace {

struct Case {
  std::vector<TargetModel> models{blob::model("front")};
  std::vector<std::vector<float>> sqrt_q{sqrtHistogram(models[0].histogram)};
  cv::Mat bins;
  EllipseHistogram hist{512, 400};
  Ellipse head = blob::pathAt(0, {320, 240});

  explicit Case(bool with_head) {
    cv::Mat img = blob::Scene().bg.clone();
    if (with_head) blob::drawHead(img, head);
    BinIndexer(HistogramLayout{}).compute(img, bins);
  }
};

}  // namespace

TEST(BackgroundModel, ThresholdsFromTheBackgroundsRho) {
  Case s(false);
  Tracker::Params p;
  p.background_frames = 2;
  p.appearance_min_rho = 0.0;  // the paper's mu + k sigma alone
  BackgroundModel bg(p);
  bg.setModels(s.models);
  EXPECT_TRUE(bg.calibrating());
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {18, 23});
  EXPECT_TRUE(bg.calibrating());  // two frames
  const double mu1 = bg.mu()[0];
  EXPECT_GT(mu1, 0.0);
  EXPECT_LT(mu1, 0.6);  // the model's colours are a head's, not the wall's
  EXPECT_GT(bg.sigma()[0], 0.0);
  EXPECT_DOUBLE_EQ(bg.threshold(0), bg.mu()[0] + 2.0 * bg.sigma()[0]);
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {18, 23});
  EXPECT_FALSE(bg.calibrating());
  EXPECT_NEAR(bg.mu()[0], mu1, 1e-12);  // the same frame twice: the same statistics

  // appearance_min_rho is a floor under mu + k sigma.
  p.appearance_min_rho = 0.95;
  BackgroundModel floor(p);
  floor.setModels(s.models);
  floor.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {18, 23});
  EXPECT_DOUBLE_EQ(floor.threshold(0), 0.95);
  ASSERT_EQ(floor.thresholds().size(), 1u);

  // A reset measures again.
  bg.resetStatistics(1);
  EXPECT_TRUE(bg.calibrating());
  EXPECT_EQ(bg.threshold(0), 0.0);
}

TEST(BackgroundModel, KnownPositionsAreLeftOutOfTheBackground) {
  Case s(true);
  Tracker::Params p;
  p.appearance_min_rho = 0.0;
  BackgroundModel blind(p), told(p);
  blind.setModels(s.models);
  told.setModels(s.models);
  blind.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {s.head.hx, s.head.hy});
  told.measure(s.bins, s.hist, s.models, s.sqrt_q, {s.head}, {});
  // Ellipses on the head raise the background's rho when nobody says where it is.
  EXPECT_GT(blind.mu()[0], told.mu()[0]);
  EXPECT_GT(blind.sigma()[0], told.sigma()[0]);
}

TEST(BackgroundModel, RingBaseOnlyAfterInitAround) {
  Case s(true);
  Tracker::Params p;  // surround_weight 0.5: the ring is in use
  BackgroundModel bg(p);
  bg.setModels(s.models);
  EXPECT_DOUBLE_EQ(bg.ringScale(), p.surround_scale);
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {s.head}, {});
  EXPECT_EQ(bg.ringBase(0), 0.0);
  bg.resetStatistics(1);
  bg.measureRingBaseNext(true);
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {s.head}, {});
  EXPECT_GT(bg.ringBase(0), 0.0);  // some of the head's colours lie around its ellipse
  // Both surround terms off: no ring.
  p.surround_weight = 0;
  p.surround_background_weight = 0;
  EXPECT_EQ(BackgroundModel(p).ringScale(), 0.0);
}

TEST(BackgroundModel, SurroundTermsChargeAnEllipseShrunkInsideTheHead) {
  Case s(true);
  Tracker::Params p;
  p.surround_background_weight = 0;  // the ring's own term alone
  BackgroundModel bg(p);
  bg.setModels(s.models);
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {s.head.hx, s.head.hy});
  auto score = [&](const Ellipse& e, double& rho) {
    s.hist.compute(s.bins, e, bg.ringScale());
    rho = s.hist.bhattacharyya(s.sqrt_q[0]);
    return bg.sampleScore(s.hist, 0, rho, s.sqrt_q[0]);
  };
  double rho_fit = 0, rho_small = 0;
  const double fit = score(s.head, rho_fit);
  const Ellipse small{s.head.x, s.head.y + 4, s.head.hx * 0.5, s.head.hy * 0.5};
  const double shrunk = score(small, rho_small);
  EXPECT_LE(fit, rho_fit);
  EXPECT_LT(shrunk, rho_small - 0.1);  // its ring is head too
  EXPECT_GT(fit, shrunk);

  // Without surround terms or weighting the score is the plain rho.
  p.surround_weight = 0;
  BackgroundModel plain(p);
  plain.setModels(s.models);
  plain.measure(s.bins, s.hist, s.models, s.sqrt_q, {}, {s.head.hx, s.head.hy});
  s.hist.compute(s.bins, small);
  const double rho = s.hist.bhattacharyya(s.sqrt_q[0]);
  EXPECT_EQ(plain.sampleScore(s.hist, 0, rho, s.sqrt_q[0]), rho);
  EXPECT_FALSE(plain.weighted());
}

TEST(BackgroundModel, BackgroundWeightingReweightsTheScore) {
  Case s(true);
  Tracker::Params p;
  p.surround_weight = 0;
  p.surround_background_weight = 0;
  p.background_weighting = 1.0;
  BackgroundModel bg(p);
  bg.setModels(s.models);
  EXPECT_FALSE(bg.weighted());
  bg.measure(s.bins, s.hist, s.models, s.sqrt_q, {s.head}, {});
  ASSERT_TRUE(bg.weighted());
  s.hist.compute(s.bins, s.head);
  const double rho = s.hist.bhattacharyya(s.sqrt_q[0]);
  EXPECT_NE(bg.sampleScore(s.hist, 0, rho, s.sqrt_q[0]), rho);
  // New models for the same background keep the weights; resetHistogram() drops them.
  bg.setModels(s.models);
  EXPECT_TRUE(bg.weighted());
  bg.resetHistogram(s.models);
  EXPECT_FALSE(bg.weighted());
}

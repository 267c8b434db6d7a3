// When the layout cue holds the target, with the colour evidence given by hand: a lock on an
// initAround() ellipse only when it looks like the target, a lock after the colour filter has
// found the target for correlation_lock_frames frames, following a moving head, letting go of a
// box that looks like the background, of a clear look-alike's lock, and on request.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "blob_scene.hpp"
#include "roomcast/tracking/correlation_lock.hpp"

using namespace roomcast::tracking;

namespace {

// rho of one model: `rho` everywhere, and the ellipses asked about.
struct FakeEvidence : CorrelationLock::Evidence {
  std::vector<double> rho{0.9};
  std::vector<Ellipse> covered, asked;
  void cover(const Ellipse& e) override { covered.push_back(e); }
  const std::vector<double>& rhoAt(const Ellipse& e) override {
    asked.push_back(e);
    return rho;
  }
};

struct Colour {
  std::vector<EllipseState> samples;
  std::vector<double> weights;
  std::vector<Hypothesis> hypotheses;
  std::vector<double> mu{0.3}, thresholds{0.6};

  CorrelationLock::Frame frame(std::int64_t index, const Ellipse& at, bool found,
                               double rho = 0.9) const {
    CorrelationLock::Frame f;
    f.index = index;
    f.rho = rho;
    f.colour_found = found;
    f.colour = at;
    f.estimate = at;
    f.samples = &samples;
    f.weights = &weights;
    f.hypotheses = &hypotheses;
    f.mu = &mu;
    f.thresholds = &thresholds;
    return f;
  }
};

cv::Mat frameWith(const Ellipse& head, cv::RNG& rng) {
  cv::Mat img = blob::background({320, 240}, 5);
  blob::drawHead(img, head);
  blob::addNoise(img, rng);
  return img;
}

cv::Point2d centre(const cv::Rect2d& b) {
  return {b.x + b.width / 2, b.y + b.height / 2};
}

const Ellipse kHead{150, 120, 18, 23};

}  // namespace

TEST(CorrelationLock, LocksOnTheInitEllipseOnlyWhenItLooksLikeTheTarget) {
  cv::RNG rng(1);
  const cv::Mat img = frameWith(kHead, rng);
  Colour colour;
  FakeEvidence evidence;
  CorrelationLock lock(Tracker::Params{});
  ASSERT_TRUE(lock.enabled());
  lock.lockOnNext(kHead);
  auto out = lock.learn(img, colour.frame(0, {60, 60, 10, 12}, false), evidence);
  EXPECT_TRUE(out.locked);
  EXPECT_TRUE(lock.locked());
  EXPECT_EQ(lock.box(), cv::Rect2d(132, 97, 36, 46));  // the init ellipse, not the estimate
  EXPECT_DOUBLE_EQ(lock.referenceRho(), 0.9);
  ASSERT_EQ(evidence.asked.size(), 1u);
  EXPECT_EQ(evidence.asked[0].x, kHead.x);

  // Below every model's threshold: no lock, and none on later frames without support.
  CorrelationLock other(Tracker::Params{});
  evidence.rho = {0.5};
  other.lockOnNext(kHead);
  out = other.learn(img, colour.frame(0, kHead, false), evidence);
  EXPECT_FALSE(out.locked);
  out = other.learn(img, colour.frame(1, kHead, false), evidence);
  EXPECT_FALSE(other.locked());
}

TEST(CorrelationLock, LocksWhereTheColourFilterHasFoundTheTargetForLockFrames) {
  cv::RNG rng(2);
  Tracker::Params p;
  p.correlation_lock_frames = 3;
  CorrelationLock lock(p);
  Colour colour;
  FakeEvidence evidence;
  const cv::Mat img = frameWith(kHead, rng);
  EXPECT_FALSE(lock.learn(img, colour.frame(0, kHead, true), evidence).locked);
  EXPECT_FALSE(lock.learn(img, colour.frame(1, kHead, false), evidence).locked);  // breaks the run
  EXPECT_FALSE(lock.learn(img, colour.frame(2, kHead, true), evidence).locked);
  EXPECT_FALSE(lock.learn(img, colour.frame(3, kHead, true), evidence).locked);
  const auto out = lock.learn(img, colour.frame(4, kHead, true), evidence);
  EXPECT_TRUE(out.locked);
  EXPECT_NEAR(centre(lock.box()).x, kHead.x, 1e-9);
  EXPECT_DOUBLE_EQ(lock.referenceRho(), 0.9);  // measured at the box
}

TEST(CorrelationLock, FollowsAMovingHeadAndWritesItsBoxAsTheEstimate) {
  cv::RNG rng(3);
  CorrelationLock lock(Tracker::Params{});
  Colour colour;
  FakeEvidence evidence;
  lock.lockOnNext(kHead);
  ASSERT_TRUE(lock.learn(frameWith(kHead, rng), colour.frame(0, kHead, false), evidence).locked);
  Ellipse head = kHead;
  for (int i = 1; i <= 20; ++i) {
    head.x += 2;
    head.y -= 1;
    const cv::Mat img = frameWith(head, rng);
    ASSERT_TRUE(lock.follow(img, i)) << "frame " << i;
    const auto out = lock.learn(img, colour.frame(i, head, true), evidence);
    EXPECT_TRUE(out.locked);
    EXPECT_GT(out.psr, 0.0);
    EXPECT_FALSE(out.restarted);
  }
  EXPECT_NEAR(centre(lock.box()).x, head.x, 3.0);
  EXPECT_NEAR(centre(lock.box()).y, head.y, 3.0);
  EllipseState s;
  lock.writeEstimate(s);
  EXPECT_DOUBLE_EQ(s.x, centre(lock.box()).x);
  EXPECT_DOUBLE_EQ(s.hx, lock.box().width / 2);
  EXPECT_NEAR(s.vx, 2.0, 1.5);
  // The box is covered (its bins made current) before it is judged.
  ASSERT_FALSE(evidence.covered.empty());
}

TEST(CorrelationLock, LetsGoOfABoxThatLooksLikeTheBackground) {
  cv::RNG rng(4);
  CorrelationLock lock(Tracker::Params{});
  Colour colour;
  FakeEvidence evidence;
  lock.lockOnNext(kHead);
  ASSERT_TRUE(lock.learn(frameWith(kHead, rng), colour.frame(0, kHead, false), evidence).locked);
  const cv::Mat img = frameWith(kHead, rng);
  ASSERT_TRUE(lock.follow(img, 1));
  evidence.rho = {0.2};  // below the background's mean rho 0.3
  const auto out = lock.learn(img, colour.frame(1, kHead, false), evidence);
  EXPECT_FALSE(out.locked);
  EXPECT_FALSE(lock.locked());
}

TEST(CorrelationLock, AClusterThatLooksClearlyMoreLikeTheTargetReleasesTheLock) {
  cv::RNG rng(5);
  CorrelationLock lock(Tracker::Params{});
  Colour colour;
  FakeEvidence evidence;
  evidence.rho = {0.7};
  lock.lockOnNext(kHead);
  ASSERT_TRUE(lock.learn(frameWith(kHead, rng), colour.frame(0, kHead, false), evidence).locked);
  // All the weight on a cluster far from the box, with rho above the first lock's + margin.
  EllipseState far;
  far.x = 280;
  far.y = 40;
  far.hx = 18;
  far.hy = 23;
  colour.samples = {far};
  colour.weights = {1.0};
  colour.hypotheses = {{280, 40, 18, 23, 1.0, 0.8}};
  const cv::Mat img = frameWith(kHead, rng);
  ASSERT_TRUE(lock.follow(img, 1));
  const auto out = lock.learn(img, colour.frame(1, kHead, false), evidence);
  EXPECT_FALSE(out.locked);
  EXPECT_FALSE(lock.locked());
  EXPECT_EQ(lock.referenceRho(), 0.0);  // that lock was on a look-alike
}

TEST(CorrelationLock, ForgetAndResetLetGo) {
  cv::RNG rng(6);
  CorrelationLock lock(Tracker::Params{});
  Colour colour;
  FakeEvidence evidence;
  lock.lockOnNext(kHead);
  ASSERT_TRUE(lock.learn(frameWith(kHead, rng), colour.frame(0, kHead, false), evidence).locked);
  lock.forget(false);
  EXPECT_FALSE(lock.locked());
  EXPECT_DOUBLE_EQ(lock.referenceRho(), 0.9);  // kept without `reference`
  lock.reset();
  EXPECT_EQ(lock.referenceRho(), 0.0);
}

TEST(CorrelationLock, OffWithTheTemplateCueOrWithoutLearning) {
  Tracker::Params p;
  p.template_weight = 1.0;
  EXPECT_FALSE(CorrelationLock(p).enabled());
  p = {};
  p.correlation_learning_rate = 0;
  CorrelationLock off(p);
  EXPECT_FALSE(off.enabled());
  Colour colour;
  FakeEvidence evidence;
  off.lockOnNext(kHead);
  cv::RNG rng(7);
  EXPECT_FALSE(off.learn(frameWith(kHead, rng), colour.frame(0, kHead, true), evidence).locked);
  EXPECT_TRUE(evidence.asked.empty());
}

// Where search samples go: onto head-sized blobs of the target's colours, not onto the
// background nor into the inside of a large area of a similar colour; nowhere when nothing in
// the frame has them.
#include <gtest/gtest.h>

#include <cmath>

#include "blob_scene.hpp"
#include "roomcast/tracking/search_proposal.hpp"

using namespace roomcast::tracking;

namespace {

const Ellipse kHead{240, 80, 18, 23};

// The fraction of `n` draws within `radius` of (x, y).
double fractionNear(const SearchProposal& p, double x, double y, double radius, int n = 400) {
  cv::RNG rng(5);
  int near = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d q = p.draw(rng);
    near += std::hypot(q.x - x, q.y - y) <= radius ? 1 : 0;
  }
  return static_cast<double>(near) / n;
}

}  // namespace

TEST(SearchProposal, DrawsOnTheHeadOfTheTargetsColours) {
  blob::Scene scene;
  cv::Mat img = scene.bg.clone();
  blob::drawHead(img, kHead);
  SearchProposal proposal(HistogramLayout{});
  proposal.build(img, {blob::model("front")}, {kHead.hx, kHead.hy}, 4);
  ASSERT_TRUE(proposal.ready());
  EXPECT_EQ(proposal.map().size(), cv::Size(320 / 4, 240 / 4));
  // A uniform draw lands within 30 px of the head about 4 % of the time.
  EXPECT_GT(fractionNear(proposal, kHead.x, kHead.y, 30), 0.8);
  // Cells lie on the grid: every draw inside the frame.
  cv::RNG rng(9);
  for (int i = 0; i < 200; ++i) {
    const cv::Point2d q = proposal.draw(rng);
    EXPECT_GE(q.x, 0);
    EXPECT_LE(q.x, 320);
    EXPECT_GE(q.y, 0);
    EXPECT_LE(q.y, 240);
  }
}

TEST(SearchProposal, PrefersAHeadSizedBlobToTheInsideOfALargeArea) {
  blob::Scene scene;
  cv::Mat img = scene.bg.clone();
  blob::drawHead(img, kHead);
  // A wall of the face's colour, much larger than a head.
  cv::rectangle(img, cv::Rect(10, 100, 150, 130), cv::Scalar(120, 160, 225), cv::FILLED);
  SearchProposal proposal(HistogramLayout{});
  proposal.build(img, {blob::model("front")}, {kHead.hx, kHead.hy}, 4);
  ASSERT_TRUE(proposal.ready());
  // The wall's inside (more than a head window from its border) draws nothing; the head
  // and the wall's rim share the draws, the head still over twice what a uniform search
  // gives it (3.7 %; the face's colour, now common in the frame, counts less).
  EXPECT_LT(fractionNear(proposal, 85, 165, 20), 0.02);
  EXPECT_GT(fractionNear(proposal, kHead.x, kHead.y, 30), 0.08);
}

TEST(SearchProposal, IsNotReadyWithoutTheTargetsColoursOrOnATinyFrame) {
  SearchProposal proposal(HistogramLayout{});
  const cv::Mat grey(120, 160, CV_8UC3, cv::Scalar(128, 128, 128));
  proposal.build(grey, {blob::model("front")}, {18, 23}, 4);
  EXPECT_FALSE(proposal.ready());
  const cv::Mat tiny(3, 3, CV_8UC3, cv::Scalar(120, 160, 225));
  proposal.build(tiny, {blob::model("front")}, {18, 23}, 4);
  EXPECT_FALSE(proposal.ready());
  // A head makes it ready; clear() forgets it.
  cv::Mat img = blob::Scene().bg.clone();
  blob::drawHead(img, kHead);
  proposal.build(img, {blob::model("front")}, {18, 23}, 4);
  EXPECT_TRUE(proposal.ready());
  proposal.clear();
  EXPECT_FALSE(proposal.ready());
}

TEST(SearchProposal, TheSameRandomDrawsGiveTheSamePoints) {
  cv::Mat img = blob::Scene().bg.clone();
  blob::drawHead(img, kHead);
  SearchProposal proposal(HistogramLayout{});
  proposal.build(img, {blob::model("front")}, {18, 23}, 4);
  ASSERT_TRUE(proposal.ready());
  cv::RNG a(42), b(42);
  for (int i = 0; i < 50; ++i) {
    const cv::Point2d p = proposal.draw(a), q = proposal.draw(b);
    EXPECT_EQ(p, q);
  }
  // Three draws per point: the cell, x, y.
  cv::RNG c(42), d(42);
  proposal.draw(c);
  d.uniform(0.0, 1.0);
  d.uniform(0.0, 1.0);
  d.uniform(0.0, 1.0);
  EXPECT_EQ(c.state, d.state);
}

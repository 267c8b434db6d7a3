#include <gtest/gtest.h>

#include "motion_test_images.hpp"
#include "roomcast/motion/feature_selector.hpp"

namespace rm = roomcast::motion;
namespace rt = roomcast::motion::test;

namespace {
const rm::Rect kAllowed{20, 20, 280, 200};  // centres allowed in a 320 x 240 frame

// Vertical step edge through the frame centre.
cv::Mat edgeFrame() {
  cv::Mat img(240, 320, CV_8U, cv::Scalar(40));
  img(cv::Rect(160, 0, 160, 240)).setTo(210);
  return img;
}
}  // namespace

TEST(FeatureSelector, PrefersTheCentreOnUniformTexture) {
  rm::FeatureSelector sel;
  const cv::Mat img = rt::texture({320, 240}, 1, 1.0);
  const rm::Feature f = sel.select(rm::greyView(img), {160, 120}, kAllowed);
  ASSERT_TRUE(f.found);
  EXPECT_TRUE(f.strong);
  EXPECT_LE(cv::norm(rm::toCv(f.centre) - cv::Point(160, 120)), 2.0);
  EXPECT_EQ(f.visited, 1);  // stops at the first candidate that meets the criteria
}

TEST(FeatureSelector, RejectsBlocksOnAnEdge) {
  rm::FeatureSelector sel;
  cv::Mat img = edgeFrame();
  double lo = 0, hi = 0;
  ASSERT_TRUE(sel.edgeMeasure(rm::greyView(img), {160, 120}, lo, hi));
  EXPECT_EQ(lo, 0.0);  // the shift along the edge does not change the block
  EXPECT_GT(hi, 1000.0);
  // The edge block has the highest variance of all, yet it is never taken.
  const rm::Feature only_edge = sel.select(rm::greyView(img), {160, 120}, kAllowed);
  ASSERT_TRUE(only_edge.found);
  EXPECT_FALSE(only_edge.strong);

  // A textured patch off the edge: every other block is flat or on the edge, so the selector
  // must walk past the edge blocks to a block that overlaps the patch.
  const cv::Rect patch(180, 130, 22, 22);
  rt::texture(patch.size(), 9, 1.0).copyTo(img(patch));
  const rm::Feature f = sel.select(rm::greyView(img), {160, 120}, kAllowed);
  ASSERT_TRUE(f.strong);
  const cv::Rect block(f.centre.x - 7, f.centre.y - 7, 15, 15);
  EXPECT_GT((block & patch).area(), 0) << "selected " << f.centre;
  EXPECT_GE(f.edge_ssd_per_px, sel.params().edge_min_ssd_per_px);
  EXPECT_GT(f.visited, 1);
}

TEST(FeatureSelector, FlatFrameHasNoStrongFeature) {
  rm::FeatureSelector sel;
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(90));
  const rm::Feature f = sel.select(rm::greyView(flat), {160, 120}, kAllowed);
  EXPECT_TRUE(f.found);
  EXPECT_FALSE(f.strong);
  EXPECT_EQ(f.visited, 26 * 26);
}

TEST(FeatureSelector, StaysInsideTheAllowedArea) {
  rm::FeatureSelector sel;
  const cv::Mat img = rt::texture({320, 240}, 2, 1.0);
  const rm::Rect allowed{150, 100, 5, 5};
  const rm::Feature f = sel.select(rm::greyView(img), {140, 100}, allowed);
  ASSERT_TRUE(f.found);
  EXPECT_TRUE(allowed.contains(f.centre));
  EXPECT_FALSE(sel.select(rm::greyView(img), {10, 10}, rm::Rect{300, 200, 2, 2}).found);
}

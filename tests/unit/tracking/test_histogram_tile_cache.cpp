// The tracker's per-frame bins: converted only in the tiles some box touches, each tile once,
// and equal there to a whole-frame conversion (grey levels too).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "roomcast/tracking/histogram_tile_cache.hpp"

using namespace roomcast::tracking;

namespace {

constexpr int kT = HistogramTileCache::kTile;

cv::Mat randomFrame(cv::Size size, int seed) {
  cv::Mat img(size, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  return img;
}

// Whether `a` and `b` agree over `roi`.
bool sameIn(const cv::Mat& a, const cv::Mat& b, const cv::Rect& roi) {
  return cv::countNonZero(a(roi) != b(roi)) == 0;
}

}  // namespace

TEST(HistogramTileCache, ConvertsOnlyTheTilesABoxTouches) {
  const cv::Mat frame = randomFrame({100, 70}, 3);  // 7 x 5 tiles, the last ones partial
  cv::Mat want_bins, want_grey;
  BinIndexer(HistogramLayout{}).compute(frame, want_bins);
  cv::cvtColor(frame, want_grey, cv::COLOR_BGR2GRAY);

  HistogramTileCache cache(HistogramLayout{});
  cache.begin(frame, true);
  // x 30 +- 2 x 4 = [22, 38], y 20 +- 2 x 5 = [10, 30]: tiles 1-2 across, 0-1 down.
  cache.mark({30, 20, 4, 5}, 2.0);
  for (int ty = 0; ty < 5; ++ty)
    for (int tx = 0; tx < 7; ++tx) EXPECT_FALSE(cache.converted(tx, ty));
  cache.convertMarked(frame);
  for (int ty = 0; ty < 5; ++ty)
    for (int tx = 0; tx < 7; ++tx)
      EXPECT_EQ(cache.converted(tx, ty), tx >= 1 && tx <= 2 && ty <= 1) << tx << "," << ty;
  const cv::Rect done(kT, 0, 2 * kT, 2 * kT);
  EXPECT_TRUE(sameIn(cache.bins(), want_bins, done));
  EXPECT_TRUE(sameIn(cache.grey(), want_grey, done));

  // cover(): a box over the image's bottom-right corner (clipped), converted at once.
  cache.cover(frame, {99, 69, 3, 3}, 1.0);
  EXPECT_TRUE(cache.converted(6, 4));
  EXPECT_FALSE(cache.converted(5, 4));
  const cv::Rect corner(6 * kT, 4 * kT, 100 - 6 * kT, 70 - 4 * kT);
  EXPECT_TRUE(sameIn(cache.bins(), want_bins, corner));
  EXPECT_TRUE(sameIn(cache.grey(), want_grey, corner));
  // A malformed ellipse converts nothing.
  cache.cover(frame, {50, 35, 0.1, 5}, 1.0);
  EXPECT_FALSE(cache.converted(3, 2));
}

TEST(HistogramTileCache, ANewFrameStartsUnconvertedAndConvertAllCoversEverything) {
  const cv::Mat first = randomFrame({64, 48}, 1), second = randomFrame({64, 48}, 2);
  HistogramTileCache cache(HistogramLayout{});
  cache.convertAll(first, false);
  for (int ty = 0; ty < 3; ++ty)
    for (int tx = 0; tx < 4; ++tx) EXPECT_TRUE(cache.converted(tx, ty));
  cv::Mat want;
  BinIndexer(HistogramLayout{}).compute(first, want);
  EXPECT_TRUE(sameIn(cache.bins(), want, {0, 0, 64, 48}));

  cache.begin(second, false);
  EXPECT_FALSE(cache.converted(0, 0));
  cache.mark({5, 5, 2, 2}, 1.0);
  cache.convertMarked(second);
  BinIndexer(HistogramLayout{}).compute(second, want);
  EXPECT_TRUE(sameIn(cache.bins(), want, {0, 0, kT, kT}));
  // A tile nobody marked still holds the first frame's bins.
  cv::Mat old;
  BinIndexer(HistogramLayout{}).compute(first, old);
  EXPECT_TRUE(sameIn(cache.bins(), old, {3 * kT, 2 * kT, kT, kT}));
  EXPECT_FALSE(cache.converted(-1, 0));
  EXPECT_FALSE(cache.converted(4, 0));
}

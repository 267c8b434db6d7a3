// Kernel, bin indexing, kernel-weighted ellipse histograms and the Bhattacharyya coefficient.
#include <gtest/gtest.h>

#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "roomcast/tracking/color_histogram.hpp"

using namespace roomcast::tracking;

TEST(Kernel, FavoursTheCentreAndVanishesAtTheRim) {
  EXPECT_FLOAT_EQ(kernelWeight(0.f), 1.f);
  EXPECT_FLOAT_EQ(kernelWeight(0.25f), 0.75f);
  EXPECT_FLOAT_EQ(kernelWeight(1.f), 0.f);
  EXPECT_FLOAT_EQ(kernelWeight(4.f), 0.f);
}

TEST(BinIndexer, MapsBgrAndHsvToTheExpectedBins) {
  cv::Mat img(1, 3, CV_8UC3);
  img.at<cv::Vec3b>(0, 0) = {255, 0, 0};
  img.at<cv::Vec3b>(0, 1) = {0, 255, 31};
  img.at<cv::Vec3b>(0, 2) = {32, 64, 255};
  cv::Mat bins;
  BinIndexer(HistogramLayout{}).compute(img, bins);
  ASSERT_EQ(bins.type(), CV_16UC1);
  EXPECT_EQ(bins.at<std::uint16_t>(0, 0), 7 * 64);
  EXPECT_EQ(bins.at<std::uint16_t>(0, 1), 7 * 8 + 0);
  EXPECT_EQ(bins.at<std::uint16_t>(0, 2), 1 * 64 + 2 * 8 + 7);
  // The vectorised path (16 pixels at a time) gives the same as the table path.
  cv::Mat wide(7, 53, CV_8UC3);
  cv::randu(wide, cv::Scalar::all(0), cv::Scalar::all(256));
  BinIndexer(HistogramLayout{}).compute(wide, bins);
  HistogramLayout odd{6, 8, 8, ColorSpace::Bgr};  // not a power of two: tables only
  cv::Mat bins_odd;
  BinIndexer(odd).compute(wide, bins_odd);
  for (int y = 0; y < wide.rows; ++y)
    for (int x = 0; x < wide.cols; ++x) {
      const cv::Vec3b p = wide.at<cv::Vec3b>(y, x);
      ASSERT_EQ(bins.at<std::uint16_t>(y, x), (p[0] >> 5) * 64 + (p[1] >> 5) * 8 + (p[2] >> 5));
      ASSERT_EQ(bins_odd.at<std::uint16_t>(y, x),
                (p[0] * 6 / 256) * 64 + (p[1] >> 5) * 8 + (p[2] >> 5));
    }
  // HSV: pure red has hue 0, full saturation and value.
  cv::Mat red(1, 1, CV_8UC3, cv::Scalar(0, 0, 255));
  BinIndexer(HistogramLayout{8, 8, 8, ColorSpace::Hsv}).compute(red, bins);
  EXPECT_EQ(bins.at<std::uint16_t>(0, 0), 0 * 64 + 7 * 8 + 7);
}

TEST(EllipseHistogram, UniformPatchFillsOneBinAndSumsToOne) {
  cv::Mat img(100, 100, CV_8UC3, cv::Scalar(200, 100, 10));
  const std::vector<float> h = ellipseHistogram(img, {50, 50, 20, 30});
  ASSERT_EQ(h.size(), 512u);
  EXPECT_NEAR(std::accumulate(h.begin(), h.end(), 0.0), 1.0, 1e-5);
  EXPECT_NEAR(h[6 * 64 + 3 * 8 + 0], 1.0, 1e-6);
}

TEST(EllipseHistogram, KernelWeightsTheCentreMoreThanTheArea) {
  // Centre disc (r < half of the ellipse) red, ring blue: the disc is 25 % of the area but
  // holds 1 - (1 - 0.25)^2 = 43.75 % of the kernel's mass.
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(255, 0, 0));
  cv::ellipse(img, {100, 100}, {20, 20}, 0, 0, 360, cv::Scalar(0, 0, 255), cv::FILLED);
  const std::vector<float> h = ellipseHistogram(img, {100, 100, 40, 40});
  const float red = h[7], blue = h[7 * 64];
  EXPECT_NEAR(red, 0.4375, 0.03);
  EXPECT_NEAR(red + blue, 1.0, 1e-5);
}

TEST(Bhattacharyya, OneForIdenticalZeroForDisjointAndSymmetric) {
  std::vector<float> p(512, 0.f), q(512, 0.f), r(512, 0.f);
  p[1] = 0.5f;
  p[2] = 0.5f;
  q[3] = 1.f;
  r[1] = 1.f;
  EXPECT_NEAR(bhattacharyya(p, p), 1.0, 1e-6);
  EXPECT_NEAR(bhattacharyya(p, q), 0.0, 1e-9);
  EXPECT_NEAR(bhattacharyya(p, r), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(bhattacharyya(r, p), bhattacharyya(p, r), 1e-9);
  EXPECT_EQ(bhattacharyya(p, std::vector<float>(64, 0.f)), 0.0);  // size mismatch
}

TEST(EllipseHistogram, AccumulatorAgreesWithTheReferenceAndSubsamplingIsClose) {
  cv::Mat img(240, 320, CV_8UC3);
  cv::RNG rng(3);
  cv::Mat small(15, 20, CV_8UC3);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::resize(small, img, img.size());
  const Ellipse e{150.3, 120.7, 60, 50};
  const std::vector<float> q = ellipseHistogram(img, e);
  cv::Mat bins;
  BinIndexer().compute(img, bins);
  EllipseHistogram full(512, 0), sub(512, 400);
  EXPECT_NEAR(full.compute(bins, e), 1.0, 0.02);
  EXPECT_NEAR(sub.compute(bins, e), 1.0, 0.1);
  const std::vector<float> sq = sqrtHistogram(q);
  EXPECT_NEAR(full.bhattacharyya(sq), 1.0, 1e-4);
  EXPECT_GT(sub.bhattacharyya(sq), 0.93);  // 400 of ~9400 pixels
  // Reused accumulator: a second ellipse does not inherit the first one's bins.
  const Ellipse other{40, 40, 20, 20};
  full.compute(bins, other);
  std::vector<float> p;
  full.normalized(p);
  EXPECT_NEAR(bhattacharyya(p, ellipseHistogram(img, other)), 1.0, 1e-4);
}

TEST(EllipseHistogram, EllipsesPartlyOrWhollyOutsideAndDegenerateAxes) {
  cv::Mat img(100, 100, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat bins;
  BinIndexer().compute(img, bins);
  EllipseHistogram h(512);
  EXPECT_NEAR(h.compute(bins, {0, 50, 20, 20}), 0.5, 0.05);  // half of it in the image
  EXPECT_FALSE(h.empty());
  EXPECT_NEAR(h.compute(bins, {0, 0, 20, 20}), 0.25, 0.05);
  EXPECT_EQ(h.compute(bins, {-100, 50, 20, 20}), 0.0);  // wholly outside
  EXPECT_TRUE(h.empty());
  EXPECT_EQ(h.bhattacharyya(std::vector<float>(512, 1.f)), 0.0);
  EXPECT_EQ(h.compute(bins, {50, 50, 0, 20}), 0.0);  // degenerate axes
  EXPECT_EQ(h.compute(bins, {50, 50, std::nan(""), 20}), 0.0);
  EXPECT_EQ(h.compute(bins, {std::numeric_limits<double>::infinity(), 50, 10, 20}), 0.0);
  EXPECT_TRUE(ellipseHistogram(img, {500, 500, 10, 10}).empty());
  EXPECT_TRUE(ellipseHistogram(cv::Mat(), {50, 50, 10, 10}).empty());
}

TEST(ParseEllipse, TakesXYHxHyAndRejectsTheRest) {
  Ellipse e;
  ASSERT_TRUE(parseEllipse("320,180.5,22,28", e));
  EXPECT_DOUBLE_EQ(e.x, 320);
  EXPECT_DOUBLE_EQ(e.y, 180.5);
  EXPECT_DOUBLE_EQ(e.hx, 22);
  EXPECT_DOUBLE_EQ(e.hy, 28);
  ASSERT_TRUE(parseEllipse(" 1,2,3,4 ", e));
  for (const char* bad :
       {"", "1,2,3", "1,2,3,4,5", "1;2;3;4", "1,2,0.5,4", "1,2,3,nan", "1,2,3,4x", "a,b,c,d"}) {
    Ellipse keep{7, 7, 7, 7};
    EXPECT_FALSE(parseEllipse(bad, keep)) << bad;
    EXPECT_DOUBLE_EQ(keep.x, 7) << bad;  // untouched on failure
  }
}

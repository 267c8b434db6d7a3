#include <random>

#include <gtest/gtest.h>

#include "motion_test_images.hpp"
#include "roomcast/motion/block_matcher.hpp"

namespace rm = roomcast::motion;
namespace rt = roomcast::motion::test;

namespace {

// The B x B block of `image` at `at`, as the engine's template view.
rm::GreyImage block(const cv::Mat& image, cv::Point at, int b = 17) {
  return rm::greyView(image(cv::Rect(at.x, at.y, b, b)));
}

// Compares fast and exhaustive on `trials` random blocks of (prev, cur). That the bounds
// prune at all is BoundsEliminateMostCandidatesOnTexture's job.
void expectLossless(const cv::Mat& prev, const cv::Mat& cur, int trials, std::uint32_t seed,
                    int b = 17, int range = 16) {
  std::mt19937 rng(seed);
  rm::FastBlockMatcher fast;
  const rm::GreyImage image = rm::greyView(cur);
  for (int t = 0; t < trials; ++t) {
    std::uniform_int_distribution<int> ux(0, prev.cols - b), uy(0, prev.rows - b);
    std::uniform_int_distribution<int> up(-range - 4, range + 4);
    const cv::Point origin(ux(rng), uy(rng));
    const rm::GreyImage tmpl = block(prev, origin, b);
    const auto window = rm::SearchWindow::around({0, 0}, range);
    const cv::Point pred(up(rng), up(rng));
    const rm::BlockMatch ref = rm::exhaustiveSearch(tmpl, image, rm::fromCv(origin), window);
    const rm::BlockMatch got =
        fast.search(tmpl, image, rm::fromCv(origin), window, rm::fromCv(pred));
    ASSERT_EQ(ref.valid, got.valid);
    ASSERT_EQ(ref.v, got.v) << "origin " << origin << " predicted " << pred;
    ASSERT_EQ(ref.ssd, got.ssd);
  }
}

}  // namespace

TEST(BlockMatcher, TieBreakKeyIsSsdThenRadiusThenDyThenDx) {
  EXPECT_TRUE(rm::isBetter(5, {9, 9}, 6, {0, 0}));
  EXPECT_TRUE(rm::isBetter(5, {1, 0}, 5, {1, 1}));
  EXPECT_TRUE(rm::isBetter(5, {1, -1}, 5, {-1, 1}));  // same |v|^2, smaller dy
  EXPECT_TRUE(rm::isBetter(5, {-1, 1}, 5, {1, 1}));   // same |v|^2 and dy, smaller dx
  EXPECT_FALSE(rm::isBetter(5, {1, 1}, 5, {1, 1}));
}

TEST(BlockMatcher, FastEqualsExhaustiveOnRandomNoise) {
  const cv::Mat a = rt::texture({160, 120}, 1, 0.0);
  const cv::Mat b = rt::texture({160, 120}, 2, 0.0);
  expectLossless(a, b, 150, 7);  // unrelated frames: worst case for the bounds
  expectLossless(a, rt::shifted(a, {5, -3}), 150, 8);
}

TEST(BlockMatcher, FastEqualsExhaustiveOnSmoothTexture) {
  const cv::Mat a = rt::texture({200, 150}, 3, 2.5);
  expectLossless(a, rt::warped(a, {2.4, -1.7}, 1.5, {100, 75}), 200, 9);
}

TEST(BlockMatcher, FastEqualsExhaustiveOnRealImages) {
  int used = 0;
  for (const char* name : {"basketball1.png", "rubberwhale1.png", "graf1.png", "aero1.jpg"}) {
    const cv::Mat a = rt::sample(name);
    if (a.empty()) continue;
    ++used;
    expectLossless(a, rt::shifted(a, {-7, 4}), 100, 11);
    expectLossless(a, rt::warped(a, {0.5, 0.25}, 3.0, {160, 120}), 100, 12);
  }
  {
    const cv::Mat a = rt::sample("basketball1.png"), b = rt::sample("basketball2.png");
    if (!a.empty() && !b.empty()) expectLossless(a, b, 150, 13);  // real motion
  }
  if (used == 0) GTEST_SKIP() << "opencv-doc sample images not installed";
}

TEST(BlockMatcher, FastEqualsExhaustiveWithTiesAndFlatRegions) {
  // Flat frame: every candidate has the same SSD; the answer is the smallest |v|.
  const cv::Mat flat(120, 160, CV_8U, cv::Scalar(128));
  expectLossless(flat, flat, 50, 21);
  rm::FastBlockMatcher fast;
  const rm::GreyImage tmpl = block(flat, {60, 50});
  for (const rm::Point pred : {rm::Point{16, 16}, rm::Point{-16, 5}, rm::Point{3, -9}}) {
    const auto got =
        fast.search(tmpl, rm::greyView(flat), {60, 50}, rm::SearchWindow::around({0, 0}, 16), pred);
    EXPECT_EQ(got.v, (rm::Point{0, 0}));
    EXPECT_EQ(got.ssd, 0u);
  }
  // Window without 0: ties among (+-4, y) rows and columns resolved by |v|^2, then dy, dx.
  const rm::SearchWindow ring{-4, 4, 3, 8};
  EXPECT_EQ(fast.search(tmpl, rm::greyView(flat), {60, 50}, ring, {4, 8}).v, (rm::Point{0, 3}));
  EXPECT_EQ(rm::exhaustiveSearch(tmpl, rm::greyView(flat), {60, 50}, ring).v, (rm::Point{0, 3}));

  // Exactly periodic texture (period 5 x 7): SSD 0 at every multiple of the period.
  cv::Mat tile = rt::texture({5, 7}, 4, 0.0), periodic;
  cv::repeat(tile, 24, 40, periodic);
  expectLossless(periodic, periodic, 80, 22);
  const rm::GreyImage pt = block(periodic, {70, 70});
  const rm::GreyImage pv = rm::greyView(periodic);
  EXPECT_EQ(fast.search(pt, pv, {70, 70}, rm::SearchWindow::around({0, 0}, 16), {10, 14}).v,
            (rm::Point{0, 0}));
  const rm::SearchWindow right{2, 16, -16, 16};
  EXPECT_EQ(fast.search(pt, pv, {70, 70}, right, {15, -15}).v, (rm::Point{5, 0}));
  EXPECT_EQ(rm::exhaustiveSearch(pt, pv, {70, 70}, right).v, (rm::Point{5, 0}));

  // Two grey levels: many exact SSD ties between unrelated candidates.
  cv::Mat two = rt::texture({160, 120}, 5, 0.0);
  cv::threshold(two, two, 127, 255, cv::THRESH_BINARY);
  expectLossless(two, rt::shifted(two, {1, 1}), 150, 23);
  cv::Mat coarse = rt::texture({160, 120}, 6, 4.0) / 64 * 64;  // 4 levels, large flat areas
  expectLossless(coarse, rt::shifted(coarse, {-2, 3}), 150, 24);
}

TEST(BlockMatcher, RecoversIntegerShiftsExactly) {
  const cv::Mat a = rt::texture({200, 160}, 30, 1.2);
  rm::FastBlockMatcher fast;
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> u(-16, 16);
  for (int t = 0; t < 60; ++t) {
    const cv::Point d(u(rng), u(rng));
    const cv::Mat b = rt::shifted(a, d);
    const cv::Point origin(91, 71);
    const auto got = fast.search(block(a, origin), rm::greyView(b), rm::fromCv(origin),
                                 rm::SearchWindow::around({0, 0}, 16), {0, 0});
    ASSERT_TRUE(got.valid);
    EXPECT_EQ(got.v, rm::fromCv(d));
    EXPECT_EQ(got.ssd, 0u);
  }
}

TEST(BlockMatcher, WindowIsClippedAtTheImageBorder) {
  const cv::Mat a = rt::texture({100, 80}, 40, 1.2);
  rm::FastBlockMatcher fast;
  const rm::Point origin{2, 60};  // 2 px from the left, 3 px from the bottom
  const rm::GreyImage tmpl = block(a, rm::toCv(origin));
  const rm::GreyImage image = rm::greyView(a);
  const auto w = rm::clipWindow(rm::SearchWindow::around({0, 0}, 16), image.size(), origin, 17);
  EXPECT_EQ(w.min_dx, -2);
  EXPECT_EQ(w.max_dy, 3);
  const auto ref = rm::exhaustiveSearch(tmpl, image, origin, rm::SearchWindow::around({0, 0}, 16));
  const auto got = fast.search(tmpl, image, origin, rm::SearchWindow::around({0, 0}, 16), {-9, 9});
  EXPECT_EQ(ref.v, (rm::Point{0, 0}));
  EXPECT_EQ(got.v, ref.v);
  // A window entirely outside the image has no answer.
  EXPECT_FALSE(fast.search(tmpl, image, origin, {-16, -10, 0, 0}, {0, 0}).valid);
  EXPECT_FALSE(rm::exhaustiveSearch(tmpl, image, origin, {-16, -10, 0, 0}).valid);
}

TEST(BlockMatcher, BoundsEliminateMostCandidatesOnTexture) {
  const cv::Mat a = rt::texture({200, 160}, 50, 1.5);
  const cv::Mat b = rt::shifted(a, {3, -2});
  rm::FastBlockMatcher fast;
  rm::SearchStats stats;
  for (int y = 30; y < 120; y += 10)
    for (int x = 30; x < 160; x += 10)
      fast.search(block(a, {x, y}), rm::greyView(b), {x, y}, rm::SearchWindow::around({0, 0}, 16),
                  {3, -2}, &stats);
  // The full SSD is needed for a small fraction of the candidates only.
  EXPECT_LT(static_cast<double>(stats.full_ssd) / stats.candidates, 0.05);
  EXPECT_GT(stats.sea_pruned + stats.ppnm_pruned, stats.candidates / 2);
}

TEST(BlockMatcher, ParabolaOffset) {
  // SSD(d) = (d - 0.3)^2 sampled at -1, 0, 1.
  EXPECT_NEAR(rm::parabolaOffset(1.69, 0.09, 0.49), 0.3, 1e-12);
  EXPECT_EQ(rm::parabolaOffset(1.0, 1.0, 1.0), 0.0);  // flat: no refinement
  EXPECT_EQ(rm::parabolaOffset(0.0, 5.0, 1.0), 0.0);  // not a minimum
}

// bench_motion: the handheld's block matching, measured on the same blocks in one run:
// exhaustive SSD search, the exact fast search, OpenCV matchTemplate(TM_SQDIFF) + minMaxLoc
// over the same search area, and whole MotionEngine steps at 320x240. Prints the ratios
// (fast vs exhaustive, fast vs matchTemplate) after the table. Measures, never asserts.
#include <array>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/motion/block_matcher.hpp"
#include "roomcast/motion/motion_engine.hpp"
#include "roomcast/motion/opencv.hpp"

namespace rm = roomcast::motion;

namespace {

constexpr int kBlock = 17;
constexpr int kRange = 16;
const char* kData = "/usr/share/doc/opencv-doc/examples/data";

cv::Mat loadGray(const std::string& name) {
  const std::string path = std::string(kData) + "/" + name;
  if (!std::filesystem::exists(path)) return {};
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE), out;
  if (img.empty()) return {};
  const double s = std::max(320.0 / img.cols, 240.0 / img.rows);
  cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
  img(cv::Rect((img.cols - 320) / 2, (img.rows - 240) / 2, 320, 240)).copyTo(out);
  return out;
}

cv::Mat proceduralTexture(std::uint32_t seed) {
  cv::Mat noise(240, 320, CV_32F), out;
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(), 1.5);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  noise.convertTo(out, CV_8U);
  return out;
}

cv::Mat shiftedCopy(const cv::Mat& in, cv::Point d) {
  cv::Mat padded, out;
  cv::copyMakeBorder(in, padded, 20, 20, 20, 20, cv::BORDER_REFLECT101);
  padded(cv::Rect(20 - d.x, 20 - d.y, in.cols, in.rows)).copyTo(out);
  return out;
}

// A block as OpenCV sees it (for matchTemplate) and as the engine does (views made once,
// outside the timed loops).
struct Block {
  const cv::Mat* cur;
  cv::Mat tmpl;
  cv::Point origin;
  rm::GreyImage cur_view, tmpl_view;
  rm::Point at;
};

// Frame pairs with real motion (basketball 1 -> 2) and known shifts of real images; blocks
// on a grid inside each frame, far enough from the border for a full +-16 window.
struct Corpus {
  std::vector<cv::Mat> prev, cur;
  std::vector<rm::GreyImage> prev_view, cur_view;
  std::vector<Block> blocks;
  std::string source;

  Corpus() {
    const cv::Mat b1 = loadGray("basketball1.png"), b2 = loadGray("basketball2.png");
    if (!b1.empty() && !b2.empty()) {
      prev.push_back(b1);
      cur.push_back(b2);
    }
    const std::pair<const char*, cv::Point> shifts[] = {
        {"rubberwhale1.png", {5, -3}}, {"graf1.png", {-7, 2}}, {"aero1.jpg", {3, 6}}};
    for (const auto& [name, d] : shifts) {
      const cv::Mat a = loadGray(name);
      if (a.empty()) continue;
      prev.push_back(a);
      cur.push_back(shiftedCopy(a, d));
    }
    source = prev.empty() ? "procedural texture (opencv-doc images absent)"
                          : "opencv-doc basketball1/2, rubberwhale1, graf1, aero1";
    if (prev.empty()) {
      prev.push_back(proceduralTexture(1));
      cur.push_back(shiftedCopy(prev.back(), {4, -2}));
    }
    for (std::size_t f = 0; f < prev.size(); ++f) {
      prev_view.push_back(rm::greyView(prev[f]));
      cur_view.push_back(rm::greyView(cur[f]));
      for (int y = 24; y + kBlock + 24 <= 240; y += 36) {
        for (int x = 24; x + kBlock + 24 <= 320; x += 36) {
          const cv::Mat tmpl = prev[f](cv::Rect(x, y, kBlock, kBlock));
          blocks.push_back({&cur[f], tmpl, {x, y}, cur_view[f], rm::greyView(tmpl), {x, y}});
        }
      }
    }
  }
};

const Corpus& corpus() {
  static const Corpus c;
  return c;
}

const rm::SearchWindow kWindow = rm::SearchWindow::around({0, 0}, kRange);

void perBlock(benchmark::State& state, std::size_t n) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["blocks"] = static_cast<double>(n);
}

void BM_Exhaustive(benchmark::State& state) {
  const Corpus& c = corpus();
  for (auto _ : state)
    for (const Block& b : c.blocks)
      benchmark::DoNotOptimize(rm::exhaustiveSearch(b.tmpl_view, b.cur_view, b.at, kWindow));
  perBlock(state, c.blocks.size());
}

// Exhaustive search with the same SIMD row kernel as the fast search's PDE stage: the ratio
// against it shows what the bounds and the spiral save, apart from vectorisation.
rm::BlockMatch exhaustiveSimd(const cv::Mat& tmpl, const cv::Mat& image, cv::Point origin) {
  const rm::SearchWindow w =
      rm::clipWindow(kWindow, {image.cols, image.rows}, rm::fromCv(origin), kBlock);
  rm::BlockMatch best;
  for (int dy = w.min_dy; dy <= w.max_dy; ++dy) {
    for (int dx = w.min_dx; dx <= w.max_dx; ++dx) {
      std::uint32_t ssd = 0;
      for (int r = 0; r < kBlock; ++r) {
        const std::uint8_t* t = tmpl.ptr<std::uint8_t>(r);
        const std::uint8_t* c = image.ptr<std::uint8_t>(origin.y + dy + r) + origin.x + dx;
        int x = 0;
#if CV_SIMD128
        const cv::v_uint8x16 d = cv::v_absdiff(cv::v_load(t), cv::v_load(c));
        cv::v_uint16x8 lo, hi;
        cv::v_expand(d, lo, hi);
        const cv::v_int16x8 l = cv::v_reinterpret_as_s16(lo), h = cv::v_reinterpret_as_s16(hi);
        ssd += cv::v_reduce_sum(cv::v_dotprod(l, l) + cv::v_dotprod(h, h));
        x = 16;
#endif
        for (; x < kBlock; ++x) ssd += (t[x] - c[x]) * (t[x] - c[x]);
      }
      const rm::Point v{dx, dy};
      if (!best.valid || rm::isBetter(ssd, v, best.ssd, best.v)) best = {true, v, ssd};
    }
  }
  return best;
}

void BM_ExhaustiveSimd(benchmark::State& state) {
  const Corpus& c = corpus();
  for (auto _ : state)
    for (const Block& b : c.blocks)
      benchmark::DoNotOptimize(exhaustiveSimd(b.tmpl, *b.cur, b.origin));
  perBlock(state, c.blocks.size());
}

void BM_Fast(benchmark::State& state) {
  const Corpus& c = corpus();
  rm::FastBlockMatcher fast;
  rm::SearchStats stats;
  for (auto _ : state)
    for (const Block& b : c.blocks)
      benchmark::DoNotOptimize(fast.search(b.tmpl_view, b.cur_view, b.at, kWindow, {0, 0}, &stats));
  perBlock(state, c.blocks.size());
  const double n = static_cast<double>(stats.candidates);
  state.counters["sea_frac"] = stats.sea_pruned / n;
  state.counters["ppnm_frac"] = stats.ppnm_pruned / n;
  state.counters["pde_frac"] = stats.pde_pruned / n;
  state.counters["full_frac"] = stats.full_ssd / n;
}

void BM_MatchTemplate(benchmark::State& state) {
  const Corpus& c = corpus();
  cv::Mat result;
  for (auto _ : state) {
    for (const Block& b : c.blocks) {
      const cv::Rect area(b.origin.x - kRange, b.origin.y - kRange, kBlock + 2 * kRange,
                          kBlock + 2 * kRange);
      cv::matchTemplate((*b.cur)(area), b.tmpl, result, cv::TM_SQDIFF);
      double lo = 0;
      cv::Point at;
      cv::minMaxLoc(result, &lo, nullptr, &at, nullptr);
      benchmark::DoNotOptimize(at);
    }
  }
  perBlock(state, c.blocks.size());
}

// Engine steps over frame pairs of the corpus (320x240). `reselect` forces a feature
// selection in every step (the worst case: selection + block search + rotation).
void engineStep(benchmark::State& state, rm::MotionMode mode, bool reselect) {
  const Corpus& c = corpus();
  rm::MotionParams p;
  p.mode = mode;
  rm::MotionEngine engine(p);
  std::size_t f = 0;
  bool second = false;
  engine.step(c.prev_view[0]);
  for (auto _ : state) {
    // Alternate prev/cur of one pair so every step has real motion to find.
    const rm::GreyImage& frame = second ? c.prev_view[f] : c.cur_view[f];
    if (reselect) engine.requestReselect();
    benchmark::DoNotOptimize(engine.step(frame));
    second = !second;
    if (!second) {
      f = (f + 1) % c.prev.size();
      state.PauseTiming();
      engine.reset();
      engine.step(c.prev_view[f]);
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_EngineStepTranslation(benchmark::State& s) {
  engineStep(s, rm::MotionMode::Translation, false);
}
void BM_EngineStepTranslationReselect(benchmark::State& s) {
  engineStep(s, rm::MotionMode::Translation, true);
}
void BM_EngineStepRotationReselect(benchmark::State& s) {
  engineStep(s, rm::MotionMode::Rotation, true);
}

BENCHMARK(BM_Exhaustive)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ExhaustiveSimd)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Fast)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MatchTemplate)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EngineStepTranslation)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EngineStepTranslationReselect)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EngineStepRotationReselect)->Unit(benchmark::kMicrosecond);

// The machine may be shared: besides Google Benchmark's table (each benchmark measured at
// its own time), every block is timed by every method in turn, in thread CPU time, and each
// (block, method) keeps its fastest of several rounds; load that comes and goes then affects
// all methods alike. Engine steps are timed one by one and summarised by the median.
double threadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

template <typename F>
double cpuUs(F&& f) {
  const double t0 = threadCpuUs();
  f();
  return threadCpuUs() - t0;
}

struct Paired {
  double exhaustive = 0, exhaustive_simd = 0, fast = 0, match_template = 0;
};

Paired paired(int rounds) {
  const Corpus& c = corpus();
  rm::FastBlockMatcher fast;
  cv::Mat result;
  double overhead = 1e300;
  for (int i = 0; i < 1000; ++i) overhead = std::min(overhead, cpuUs([] {}));
  const std::size_t n = c.blocks.size();
  std::vector<std::array<double, 4>> best(n, {1e300, 1e300, 1e300, 1e300});
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t i = 0; i < n; ++i) {
      const Block& b = c.blocks[i];
      auto& t = best[i];
      t[0] = std::min(
          t[0], cpuUs([&] {
            benchmark::DoNotOptimize(rm::exhaustiveSearch(b.tmpl_view, b.cur_view, b.at, kWindow));
          }));
      t[1] = std::min(
          t[1], cpuUs([&] { benchmark::DoNotOptimize(exhaustiveSimd(b.tmpl, *b.cur, b.origin)); }));
      t[2] = std::min(
          t[2], cpuUs([&] {
            benchmark::DoNotOptimize(fast.search(b.tmpl_view, b.cur_view, b.at, kWindow, {0, 0}));
          }));
      t[3] = std::min(t[3], cpuUs([&] {
                        const cv::Rect area(b.origin.x - kRange, b.origin.y - kRange,
                                            kBlock + 2 * kRange, kBlock + 2 * kRange);
                        cv::matchTemplate((*b.cur)(area), b.tmpl, result, cv::TM_SQDIFF);
                        cv::Point at;
                        cv::minMaxLoc(result, nullptr, nullptr, &at, nullptr);
                        benchmark::DoNotOptimize(at);
                      }));
    }
  }
  Paired p;
  for (const auto& t : best) {
    p.exhaustive += std::max(0.0, t[0] - overhead) / n;
    p.exhaustive_simd += std::max(0.0, t[1] - overhead) / n;
    p.fast += std::max(0.0, t[2] - overhead) / n;
    p.match_template += std::max(0.0, t[3] - overhead) / n;
  }
  return p;
}

// Median thread-CPU time of one engine step over all frame pairs of the corpus.
double engineMedianUs(rm::MotionMode mode, bool reselect, int steps) {
  const Corpus& c = corpus();
  rm::MotionParams p;
  p.mode = mode;
  std::vector<double> t;
  for (std::size_t f = 0; f < c.prev.size(); ++f) {
    rm::MotionEngine engine(p);
    engine.step(c.prev_view[f]);
    for (int i = 0; i < steps; ++i) {
      if (reselect) engine.requestReselect();
      const rm::GreyImage& frame = i % 2 ? c.prev_view[f] : c.cur_view[f];
      t.push_back(cpuUs([&] { benchmark::DoNotOptimize(engine.step(frame)); }));
    }
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  const Corpus& c = corpus();
  std::cout << "\nblocks: " << c.blocks.size() << " of 17x17, window +-16, prediction (0,0), from "
            << c.source << "\n";
  const Paired p = paired(7);
  std::cout << "paired (thread CPU, fastest of 7 rounds per block), per block: exhaustive "
            << p.exhaustive << " us, exhaustive+SIMD " << p.exhaustive_simd << " us, fast "
            << p.fast << " us, matchTemplate+minMaxLoc " << p.match_template << " us\n";
  std::cout << "ratio exhaustive/fast: " << p.exhaustive / p.fast << " (goal >= 10)\n";
  std::cout << "ratio exhaustive+SIMD/fast: " << p.exhaustive_simd / p.fast << "\n";
  std::cout << "ratio matchTemplate/fast: " << p.match_template / p.fast << " (goal > 1)\n";
  std::cout << "engine step 320x240 (median thread CPU): translation "
            << engineMedianUs(rm::MotionMode::Translation, false, 200)
            << " us; translation with selection every step "
            << engineMedianUs(rm::MotionMode::Translation, true, 200)
            << " us; rotation (2 blocks) with selection of both every step "
            << engineMedianUs(rm::MotionMode::Rotation, true, 200) << " us (goal <= 100)\n";
  benchmark::Shutdown();
  return 0;
}

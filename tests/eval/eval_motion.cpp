// roomcast-eval motion: the handheld motion engine on real images.
//   --pair A.png B.png      the engine's vector between two images (dx, dy, dtheta, confidence)
//   --image PATH... --shifts N
//                           N copies per image with known motion (integer shifts, sub-pixel
//                           shifts, rotations up to --max-rotation-deg, sensor noise) and the
//                           figures: lossless, integer_recovered, subpixel_rms_px,
//                           rotation_rms_deg, adaptive window agreement, timings.
#include <cmath>
#include <ctime>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval_registry.hpp"
#include "roomcast/motion/block_matcher.hpp"
#include "roomcast/motion/motion_engine.hpp"
#include "roomcast/motion/opencv.hpp"

namespace rm = roomcast::motion;

namespace {

constexpr double kPi = 3.14159265358979323846;

double threadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

struct Options {
  std::vector<std::string> pair;
  std::vector<std::string> images;
  int shifts = 0;
  bool json = false;
  std::string mode = "translation";
  std::string size = "320x240";
  double noise_sigma = 2.0;
  double max_rotation_deg = 5.0;
  int blocks = 20;
  unsigned seed = 1;
};

cv::Mat loadGray(const std::string& path) {
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("cannot read image " + path);
  return img;
}

// Scaled to cover `size`, centre-cropped: the handheld camera's frame.
cv::Mat toFrame(const cv::Mat& img, cv::Size size) {
  const double s = std::max(double(size.width) / img.cols, double(size.height) / img.rows);
  cv::Mat r;
  cv::resize(img, r, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return r(cv::Rect((r.cols - size.width) / 2, (r.rows - size.height) / 2, size.width, size.height))
      .clone();
}

cv::Mat noisy(const cv::Mat& in, double sigma, cv::RNG& rng) {
  if (sigma <= 0) return in.clone();
  cv::Mat n(in.size(), CV_16S), out;
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat wide;
  in.convertTo(wide, CV_16S);
  cv::add(wide, n, wide);
  wide.convertTo(out, CV_8U);
  return out;
}

// Content moved by d (sub-pixel) and rotated by angle_deg (from +x towards +y) about centre.
cv::Mat warp(const cv::Mat& in, cv::Point2d d, double angle_deg, cv::Point2d centre) {
  cv::Mat m = cv::getRotationMatrix2D(centre, -angle_deg, 1.0);
  m.at<double>(0, 2) += d.x;
  m.at<double>(1, 2) += d.y;
  cv::Mat out;
  cv::warpAffine(in, out, m, in.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT101);
  return out;
}

// Exact integer shift (pixel copies), borders reflected.
cv::Mat shift(const cv::Mat& in, cv::Point d) {
  const int p = std::max(std::abs(d.x), std::abs(d.y)) + 1;
  cv::Mat padded, out;
  cv::copyMakeBorder(in, padded, p, p, p, p, cv::BORDER_REFLECT101);
  padded(cv::Rect(p - d.x, p - d.y, in.cols, in.rows)).copyTo(out);
  return out;
}

cv::Size parseSize(const std::string& s) {
  int w = 0, h = 0;
  if (std::sscanf(s.c_str(), "%dx%d", &w, &h) != 2 || w < 64 || h < 64)
    throw std::runtime_error("--size must be WxH with both >= 64, got " + s);
  return {w, h};
}

int runPair(const Options& o) {
  const cv::Mat a = loadGray(o.pair[0]), b = loadGray(o.pair[1]);
  if (a.size() != b.size()) throw std::runtime_error("the two images differ in size");
  rm::MotionParams p;
  p.mode = o.mode == "rotation" ? rm::MotionMode::Rotation : rm::MotionMode::Translation;
  rm::MotionEngine engine(p);
  engine.step(rm::greyView(a));
  const auto blocks = engine.blocks();  // where the vector is measured
  const rm::MotionResult r = engine.step(rm::greyView(b));
  // The reference answer for the (first) block, to show the fast search's is the same.
  const rm::BlockMatch ref =
      blocks.empty()
          ? rm::BlockMatch{}
          : rm::exhaustiveSearch(blocks[0].tmpl.view(), rm::greyView(b), blocks[0].origin,
                                 rm::SearchWindow::around({0, 0}, p.search_px));
  nlohmann::json j = {{"a", o.pair[0]},
                      {"b", o.pair[1]},
                      {"mode", o.mode},
                      {"valid", r.valid},
                      {"dx", r.dx},
                      {"dy", r.dy},
                      {"dtheta", r.dtheta},
                      {"dtheta_deg", r.dtheta * 180.0 / kPi},
                      {"confidence", r.confidence},
                      {"integer_dx", r.integer.x},
                      {"integer_dy", r.integer.y},
                      {"ssd", r.ssd},
                      {"exhaustive_dx", ref.v.x},
                      {"exhaustive_dy", ref.v.y},
                      {"exhaustive_ssd", ref.ssd}};
  if (!blocks.empty())
    j["block_centre"] = {blocks[0].origin.x + p.block_px / 2, blocks[0].origin.y + p.block_px / 2};
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    std::printf("dx %.3f dy %.3f dtheta %.4f rad (%.3f deg) confidence %.3f valid %d\n", r.dx, r.dy,
                r.dtheta, r.dtheta * 180.0 / kPi, r.confidence, r.valid ? 1 : 0);
    std::printf("integer (%d, %d) ssd %u; exhaustive (%d, %d) ssd %u\n", r.integer.x, r.integer.y,
                r.ssd, ref.v.x, ref.v.y, ref.ssd);
  }
  return r.valid ? 0 : 1;
}

int runShifts(const Options& o) {
  const cv::Size size = parseSize(o.size);
  std::mt19937 rng(o.seed);
  cv::RNG noise_rng(o.seed);
  std::uniform_int_distribution<int> ushift(-15, 15), ublock_x(0, size.width - 17),
      ublock_y(0, size.height - 17), upred(-16, 16), uaccel(-2, 2), uvel(-8, 8);
  std::uniform_real_distribution<double> usub(-8.0, 8.0),
      urot(-o.max_rotation_deg, o.max_rotation_deg), utrans(-4.0, 4.0);

  long blocks = 0, lossless = 0, int_trials = 0, int_ok = 0, sub_n = 0, rot_n = 0, rot_valid = 0;
  long adaptive_steps = 0, adaptive_same = 0, adaptive_ok = 0, full_ok = 0;
  double sub_sq = 0, rot_sq = 0, rot_max = 0, t_fast = 0, t_exh = 0, t_step = 0;
  long steps = 0;
  rm::FastBlockMatcher fast;
  rm::SearchStats stats;
  const rm::SearchWindow window = rm::SearchWindow::around({0, 0}, 16);
  rm::MotionParams rot_params;
  rot_params.mode = rm::MotionMode::Rotation;
  rm::MotionParams adaptive_params;
  adaptive_params.adaptive_window = true;

  for (const std::string& path : o.images) {
    const cv::Mat img = toFrame(loadGray(path), size);
    const cv::Point2d centre((size.width - 1) / 2.0, (size.height - 1) / 2.0);
    for (int n = 0; n < o.shifts; ++n) {
      // 1. Integer shift: the engine's vector, and fast vs exhaustive on random blocks.
      const cv::Point d(ushift(rng), ushift(rng));
      const cv::Mat a = noisy(img, o.noise_sigma, noise_rng);
      const cv::Mat b = noisy(shift(img, d), o.noise_sigma, noise_rng);
      {
        rm::MotionEngine engine;
        engine.step(rm::greyView(a));
        const double t0 = threadCpuUs();
        const rm::MotionResult r = engine.step(rm::greyView(b));
        t_step += threadCpuUs() - t0;
        ++steps;
        ++int_trials;
        if (r.valid && r.integer == rm::fromCv(d)) ++int_ok;
      }
      for (int k = 0; k < o.blocks; ++k) {
        const cv::Point origin(ublock_x(rng), ublock_y(rng));
        const rm::GreyImage tmpl = rm::greyView(a(cv::Rect(origin, cv::Size(17, 17))));
        const cv::Point pred(upred(rng), upred(rng));
        double t0 = threadCpuUs();
        const rm::BlockMatch ref =
            rm::exhaustiveSearch(tmpl, rm::greyView(b), rm::fromCv(origin), window);
        t_exh += threadCpuUs() - t0;
        t0 = threadCpuUs();
        const rm::BlockMatch got = fast.search(tmpl, rm::greyView(b), rm::fromCv(origin), window,
                                               rm::fromCv(pred), &stats);
        t_fast += threadCpuUs() - t0;
        ++blocks;
        if (ref.valid == got.valid && ref.v == got.v && ref.ssd == got.ssd) ++lossless;
      }
      // 2. Sub-pixel shift.
      {
        const cv::Point2d ds(usub(rng), usub(rng));
        rm::MotionEngine engine;
        engine.step(rm::greyView(a));
        const rm::MotionResult r =
            engine.step(rm::greyView(noisy(warp(img, ds, 0.0, centre), o.noise_sigma, noise_rng)));
        if (r.valid) {
          sub_sq += (r.dx - ds.x) * (r.dx - ds.x) + (r.dy - ds.y) * (r.dy - ds.y);
          ++sub_n;
        }
      }
      // 3. Rotation (two blocks) with a translation.
      {
        const double ang = urot(rng);
        const cv::Point2d t(utrans(rng), utrans(rng));
        rm::MotionEngine engine(rot_params);
        engine.step(rm::greyView(a));
        const rm::MotionResult r =
            engine.step(rm::greyView(noisy(warp(img, t, ang, centre), o.noise_sigma, noise_rng)));
        ++rot_n;
        if (r.valid) {
          ++rot_valid;
          const double e = r.dtheta * 180.0 / kPi - ang;
          rot_sq += e * e;
          rot_max = std::max(rot_max, std::abs(e));
        }
      }
      // 4. Adaptive window vs full window on a 6-frame pan with acceleration.
      {
        rm::MotionEngine full, adaptive(adaptive_params);
        cv::Point pos(0, 0), v(uvel(rng), uvel(rng));
        const cv::Mat f0 = noisy(img, o.noise_sigma, noise_rng);
        full.step(rm::greyView(f0));
        adaptive.step(rm::greyView(f0));
        for (int s = 0; s < 6; ++s) {
          v += cv::Point(uaccel(rng), uaccel(rng));
          v.x = std::clamp(v.x, -15, 15);
          v.y = std::clamp(v.y, -15, 15);
          pos += v;
          const cv::Mat f = noisy(shift(img, pos), o.noise_sigma, noise_rng);
          const rm::MotionResult rf = full.step(rm::greyView(f)),
                                 ra = adaptive.step(rm::greyView(f));
          ++adaptive_steps;
          if (rf.valid && ra.valid && rf.integer == ra.integer) ++adaptive_same;
          if (ra.valid && ra.integer == rm::fromCv(v)) ++adaptive_ok;
          if (rf.valid && rf.integer == rm::fromCv(v)) ++full_ok;
        }
      }
    }
  }
  auto frac = [](long a, long b) { return b > 0 ? static_cast<double>(a) / b : 0.0; };
  const double cand = static_cast<double>(std::max<std::uint64_t>(1, stats.candidates));
  nlohmann::json j = {{"images", o.images},
                      {"shifts_per_image", o.shifts},
                      {"frame", o.size},
                      {"noise_sigma", o.noise_sigma},
                      {"blocks_compared", blocks},
                      {"lossless", frac(lossless, blocks)},
                      {"integer_trials", int_trials},
                      {"integer_recovered", frac(int_ok, int_trials)},
                      {"subpixel_trials", sub_n},
                      {"subpixel_rms_px", sub_n ? std::sqrt(sub_sq / sub_n) : 0.0},
                      {"rotation_trials", rot_n},
                      {"rotation_valid", frac(rot_valid, rot_n)},
                      {"max_rotation_deg", o.max_rotation_deg},
                      {"rotation_rms_deg", rot_valid ? std::sqrt(rot_sq / rot_valid) : 0.0},
                      {"rotation_max_error_deg", rot_max},
                      {"adaptive_steps", adaptive_steps},
                      {"adaptive_same_as_full", frac(adaptive_same, adaptive_steps)},
                      {"adaptive_integer_recovered", frac(adaptive_ok, adaptive_steps)},
                      {"full_integer_recovered_on_pans", frac(full_ok, adaptive_steps)},
                      {"exhaustive_us_per_block", blocks ? t_exh / blocks : 0.0},
                      {"fast_us_per_block", blocks ? t_fast / blocks : 0.0},
                      {"speedup_exhaustive_over_fast", t_fast > 0 ? t_exh / t_fast : 0.0},
                      {"engine_step_us", steps ? t_step / steps : 0.0},
                      {"pruned_sea", stats.sea_pruned / cand},
                      {"pruned_ppnm", stats.ppnm_pruned / cand},
                      {"pruned_pde", stats.pde_pruned / cand},
                      {"full_ssd", stats.full_ssd / cand}};
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    for (const auto& [k, v] : j.items())
      if (k != "images") std::cout << k << ": " << v.dump() << "\n";
  }
  return lossless == blocks ? 0 : 1;
}

const roomcast::eval::Registrar kMotion(
    "motion", "handheld motion engine: vector between two images, or accuracy on known shifts",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto o = std::make_shared<Options>();
      auto* pair =
          app.add_option("--pair", o->pair, "two images A B: print the vector A -> B")->expected(2);
      auto* images =
          app.add_option("--image", o->images, "real images to make known-motion copies of")
              ->check(CLI::ExistingFile);
      app.add_option("--shifts", o->shifts, "copies per image (with --image)")
          ->check(CLI::Range(1, 100000));
      app.add_option("--mode", o->mode, "translation or rotation (with --pair)")
          ->check(CLI::IsMember({"translation", "rotation", "mouse"}));
      app.add_option("--size", o->size, "frame size the images are scaled and cropped to")
          ->capture_default_str();
      app.add_option("--noise-sigma", o->noise_sigma, "sensor noise, 8-bit levels")
          ->capture_default_str();
      app.add_option("--max-rotation-deg", o->max_rotation_deg, "rotations up to this per frame")
          ->capture_default_str();
      app.add_option("--blocks", o->blocks, "random blocks per copy for fast vs exhaustive")
          ->capture_default_str();
      app.add_option("--seed", o->seed, "random seed")->capture_default_str();
      app.add_flag("--json", o->json, "one JSON object on stdout");
      pair->excludes(images);
      return [o, pair, images]() {
        if (o->mode == "mouse") o->mode = "translation";
        if (pair->count() > 0) return runPair(*o);
        if (images->count() > 0 && o->shifts > 0) return runShifts(*o);
        std::cerr << "roomcast-eval motion: give --pair A B, or --image PATH... --shifts N\n";
        return 2;
      };
    });

}  // namespace

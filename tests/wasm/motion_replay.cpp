// motion_replay: the native half of the native/WASM comparison of the motion engine
// (tests/wasm/README.md). `frames` writes a clip of grey frames made from the Debian
// opencv-doc photographs, moved and turned by a known random walk (a camera panning and
// rolling over a picture); `run` feeds a clip to the engine through the same C interface the
// phone page's WebAssembly uses (client/motion/wasm/motion_api.h) and prints one line per
// frame with every double as its 64-bit pattern, so two builds compare bit for bit with
// diff. motion_replay.js is the other half (the WASM module under node).
//
// Clip file: the line "RCGREY <width> <height> <frames>\n", then the frames' pixels, rows
// packed.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "motion_api.h"

namespace {

constexpr const char* kOpencvData = "/usr/share/doc/opencv-doc/examples/data";

// The picture resized to cover `size`, grey.
cv::Mat cover(const cv::Mat& img, cv::Size size) {
  const double s = std::max(double(size.width) / img.cols, double(size.height) / img.rows);
  cv::Mat r;
  cv::resize(img, r, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return r;
}

int writeFrames(const std::string& out, const std::vector<std::string>& images, int per_image,
                double max_speed_px, double max_turn_deg) {
  const cv::Size size{320, 240};
  std::ofstream f(out, std::ios::binary);
  if (!f) {
    std::cerr << "motion_replay: cannot write " << out << "\n";
    return 1;
  }
  std::vector<cv::Mat> frames;
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const std::string& name : images) {
    const std::string path =
        name.find('/') == std::string::npos ? std::string(kOpencvData) + "/" + name : name;
    const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      std::cerr << "motion_replay: cannot read " << path << "\n";
      return 77;
    }
    // The picture at twice the frame size; the camera's view wanders inside it.
    const cv::Mat big = cover(img, {size.width * 2, size.height * 2});
    cv::Point2d pos{big.cols / 2.0, big.rows / 2.0}, vel{};
    double angle = 0.0, turn = 0.0;
    for (int i = 0; i < per_image; ++i) {
      vel.x = std::clamp(vel.x + unit(rng), -max_speed_px, max_speed_px);
      vel.y = std::clamp(vel.y + unit(rng), -max_speed_px, max_speed_px);
      turn = std::clamp(turn + 0.5 * unit(rng), -max_turn_deg, max_turn_deg);
      pos.x = std::clamp(pos.x + vel.x, size.width * 0.75, big.cols - size.width * 0.75);
      pos.y = std::clamp(pos.y + vel.y, size.height * 0.75, big.rows - size.height * 0.75);
      angle += turn;
      // The frame's centre sits at pos, turned by angle: map frame pixels into the picture.
      cv::Mat m = cv::getRotationMatrix2D(pos, angle, 1.0);
      m.at<double>(0, 2) -= pos.x - size.width / 2.0;
      m.at<double>(1, 2) -= pos.y - size.height / 2.0;
      cv::Mat frame;
      cv::warpAffine(big, frame, m, size, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
      frames.push_back(frame);
    }
  }
  f << "RCGREY " << size.width << " " << size.height << " " << frames.size() << "\n";
  for (const cv::Mat& fr : frames)
    for (int y = 0; y < fr.rows; ++y) f.write(reinterpret_cast<const char*>(fr.ptr(y)), fr.cols);
  std::cerr << "motion_replay: wrote " << frames.size() << " frames of " << size.width << "x"
            << size.height << " to " << out << "\n";
  return f ? 0 : 1;
}

std::string bits(double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  char s[17];
  std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(u));
  return s;
}

int run(const std::string& path, const std::string& mode, int repeat) {
  std::ifstream f(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0, n = 0;
  if (!(f >> magic >> w >> h >> n) || magic != "RCGREY" || w <= 0 || h <= 0 || n <= 0 ||
      f.get() != '\n') {
    std::cerr << "motion_replay: " << path << " is not a clip (RCGREY w h n)\n";
    return 1;
  }
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(w) * h * n);
  if (!f.read(reinterpret_cast<char*>(pixels.data()),
              static_cast<std::streamsize>(pixels.size()))) {
    std::cerr << "motion_replay: " << path << " ends before its " << n << " frames\n";
    return 1;
  }
  std::vector<double> times_us;
  for (int r = 0; r < std::max(1, repeat); ++r) {
    RcMotion* e = rc_motion_create(mode == "rotation" ? 1 : 0, 0, 0, 0);
    for (int i = 0; i < n; ++i) {
      std::uint8_t* buf = rc_motion_frame(e, w, h, 1);
      std::memcpy(buf, pixels.data() + static_cast<std::size_t>(w) * h * i,
                  static_cast<std::size_t>(w) * h);
      const auto t0 = std::chrono::steady_clock::now();
      rc_motion_step_grey(e, buf, w, h, w);
      const auto t1 = std::chrono::steady_clock::now();
      // The first run warms caches up (and the JIT in motion_replay.js): timed only alone.
      if (r > 0 || repeat <= 1)
        times_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r > 0) continue;
      const double* res = rc_motion_result(e);
      std::cout << i;
      for (int k = 0; k < RC_MOTION_RESULT_SIZE; ++k) std::cout << " " << bits(res[k]);
      std::cout << "\n";
    }
    rc_motion_destroy(e);
  }
  std::sort(times_us.begin(), times_us.end());
  const auto pct = [&](double p) {
    return times_us[std::min(times_us.size() - 1, static_cast<std::size_t>(p * times_us.size()))];
  };
  std::fprintf(stderr, "native %s %s mode=%s frames=%zu p50_us=%.1f p99_us=%.1f\n",
               rc_motion_simd(), path.c_str(), mode.c_str(), times_us.size(), pct(0.5), pct(0.99));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "motion_replay: the motion engine's native run of a grey clip, to compare with "
      "its WebAssembly build (motion_replay.js)"};
  app.require_subcommand(1);
  auto* frames = app.add_subcommand("frames", "write a clip from opencv-doc photographs");
  std::string out;
  std::vector<std::string> images{"basketball1.png", "rubberwhale1.png", "graf1.png", "aero1.jpg"};
  int per_image = 80;
  double speed = 6.0, turn = 2.0;
  frames->add_option("--out", out, "clip file to write")->required();
  frames->add_option("--image", images, "photographs (names in opencv-doc's data, or paths)");
  frames->add_option("--frames-per-image", per_image, "frames per photograph")
      ->check(CLI::Range(2, 10000));
  frames->add_option("--max-speed-px", speed, "largest motion per frame, pixels");
  frames->add_option("--max-turn-deg", turn, "largest turn per frame, degrees");
  auto* runc = app.add_subcommand("run", "print the engine's vectors for a clip");
  std::string clip, mode = "translation";
  int repeat = 1;
  runc->add_option("--frames", clip, "clip file")->required();
  runc->add_option("--mode", mode, "translation or rotation")
      ->check(CLI::IsMember({"translation", "rotation"}));
  runc->add_option("--repeat", repeat, "runs of the clip for the timing (vectors printed once)");
  CLI11_PARSE(app, argc, argv);
  if (frames->parsed()) return writeFrames(out, images, per_image, speed, turn);
  return run(clip, mode, repeat);
}

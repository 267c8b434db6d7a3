// roomcast-eval face: the seed's experiment (ego-motion compensated face detection),
// reproduced on real photographs and on Debian's Megamind.avi.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/face_detector.hpp"
#include "roomcast/imu/imu.hpp"

namespace roomcast::eval {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RefFace {
  cv::Point2d centre;
  double size = 0;
};

// dlib imglab XML boxes (<image file='x.jpg'> <box top= left= width= height=/>) beside the image.
std::vector<cv::Rect> groundTruthBoxes(const fs::path& image) {
  std::vector<cv::Rect> boxes;
  for (const char* name : {"testing.xml", "training.xml"}) {
    std::ifstream in(image.parent_path() / name);
    if (!in) continue;
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    const std::string key = "file='" + image.filename().string() + "'";
    auto pos = text.find(key);
    if (pos == std::string::npos) continue;
    const auto end = text.find("</image>", pos);
    const std::string block = text.substr(pos, end - pos);
    std::regex box_re("<box top='(-?\\d+)' left='(-?\\d+)' width='(\\d+)' height='(\\d+)'");
    for (auto it = std::sregex_iterator(block.begin(), block.end(), box_re);
         it != std::sregex_iterator(); ++it) {
      boxes.emplace_back(std::stoi((*it)[2]), std::stoi((*it)[1]), std::stoi((*it)[3]),
                         std::stoi((*it)[4]));
    }
  }
  return boxes;
}

cv::Point2d apply(const cv::Matx23d& m, const cv::Point2d& p) {
  return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2), m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2)};
}

bool matches(const RefFace& ref, const cv::Point2d& centre, double size) {
  return cv::norm(ref.centre - centre) < 0.5 * ref.size && size > 0.5 * ref.size &&
         size < 2.0 * ref.size;
}

// Content rotated counter-clockwise by `angle_deg` on an enlarged canvas (nothing cropped).
cv::Mat rotateContent(const cv::Mat& img, double angle_deg, cv::Matx23d& warp) {
  cv::Size canvas;
  warp = uprightWarp(img.size(), -angle_deg, 1.0, canvas);
  cv::Mat out;
  cv::warpAffine(img, out, warp, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

// Roll as the handheld would estimate it: the accelerometer of a device at `true_roll`,
// with `noise_deg` of angular noise, through the gravity filter.
double simulatedImuRoll(double true_roll, double noise_deg, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_deg);
  imu::GravityFilter filter;
  imu::ImuReading r;
  r.accel = imu::accelForRoll(true_roll + noise(rng), 0.0);
  filter.update(r);
  return filter.rollDeg();
}

struct Counts {
  int hits_standard = 0, hits_compensated = 0, total = 0;
};

// Scores one rotated frame for both detectors against the reference faces.
void scoreFrame(UprightFaceDetector& det, const cv::Mat& frame, const std::vector<RefFace>& refs,
                double angle, double imu_roll, Counts& c) {
  cv::Matx23d warp;
  const cv::Mat rotated = std::abs(angle) < 1e-9 ? frame : rotateContent(frame, angle, warp);
  std::vector<RefFace> moved = refs;
  if (std::abs(angle) >= 1e-9)
    for (auto& r : moved) r.centre = apply(warp, r.centre);
  const auto standard = det.detectStandard(rotated);
  const auto compensated = det.detect(rotated, imu_roll);
  for (const auto& r : moved) {
    ++c.total;
    if (std::any_of(standard.begin(), standard.end(), [&](const cv::Rect& s) {
          return matches(r, (s.tl() + s.br()) * 0.5, s.width);
        }))
      ++c.hits_standard;
    if (std::any_of(compensated.begin(), compensated.end(), [&](const FaceDetection& d) {
          return matches(r, d.box.center, d.box.size.width);
        }))
      ++c.hits_compensated;
  }
}

std::vector<RefFace> referenceFaces(UprightFaceDetector& det, const cv::Mat& img,
                                    const std::vector<cv::Rect>& gt) {
  std::vector<RefFace> refs;
  for (const cv::Rect& r : det.detectStandard(img)) {
    if (!gt.empty() &&
        std::none_of(gt.begin(), gt.end(), [&](const cv::Rect& g) { return iou(g, r) > 0.3; }))
      continue;  // a false positive of the standard detector is not a face to find
    refs.push_back({(r.tl() + r.br()) * 0.5, static_cast<double>(r.width)});
  }
  return refs;
}

void drawPlot(const std::vector<double>& angles, const std::vector<double>& standard,
              const std::vector<double>& compensated, const std::string& path) {
  const int W = 900, H = 520, L = 70, R = 30, T = 50, B = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double a) { return L + (a + 180.0) / 360.0 * (W - L - R); };
  auto py = [&](double v) { return T + (1.0 - v) * (H - T - B); };
  for (int a = -180; a <= 180; a += 45) {
    cv::line(img, {int(px(a)), T}, {int(px(a)), H - B}, cv::Scalar(225, 225, 225));
    cv::putText(img, std::to_string(a), {int(px(a)) - 14, H - B + 22}, cv::FONT_HERSHEY_SIMPLEX,
                0.5, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  for (int i = 0; i <= 10; i += 2) {
    const double v = i / 10.0;
    cv::line(img, {L, int(py(v))}, {W - R, int(py(v))}, cv::Scalar(225, 225, 225));
    cv::putText(img, cv::format("%.1f", v), {L - 40, int(py(v)) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(80, 80, 80));
  auto curve = [&](const std::vector<double>& v, cv::Scalar colour) {
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const cv::Point p(int(px(angles[i])), int(py(v[i])));
      cv::circle(img, p, 4, colour, cv::FILLED, cv::LINE_AA);
      if (i) cv::line(img, {int(px(angles[i - 1])), int(py(v[i - 1]))}, p, colour, 2, cv::LINE_AA);
    }
  };
  curve(standard, cv::Scalar(40, 40, 220));
  curve(compensated, cv::Scalar(40, 160, 40));
  cv::putText(img, "Face detection rate vs in-plane rotation (deg)", {L, 30},
              cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  const int lx = int(px(60)), ly = int(py(0.62));
  cv::line(img, {lx, ly}, {lx + 30, ly}, cv::Scalar(40, 40, 220), 2);
  cv::putText(img, "standard Viola-Jones", {lx + 38, ly + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::line(img, {lx, ly + 22}, {lx + 30, ly + 22}, cv::Scalar(40, 160, 40), 2);
  cv::putText(img, "IMU compensated", {lx + 38, ly + 27}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write plot " + path);
}

// The timing medians: the upper middle sample, as this eval has always reported them.
double median(std::vector<double> v) {
  return percentile(std::move(v), 50, 0);
}

struct Options {
  std::vector<std::string> images;
  std::string video = "/usr/share/doc/opencv-doc/examples/data/Megamind.avi";
  int video_frames = 90;
  double step_deg = 15;
  double noise_deg = 2;
  int max_width = 640;
  int seed = 1;
  double max_canvas_ratio = UprightFaceDetector::Params{}.max_canvas_area_ratio;
  bool json = false;
  std::string plot;
};

int run(const Options& o) {
  UprightFaceDetector::Params dp;
  dp.max_canvas_area_ratio = o.max_canvas_ratio;
  UprightFaceDetector det(dp);
  std::mt19937 rng(static_cast<unsigned>(o.seed));
  std::vector<double> angles;
  for (double a = -180; a <= 180 + 1e-9; a += o.step_deg) angles.push_back(a);

  // --- photographs, rotated in-plane
  std::vector<Counts> per_angle(angles.size());
  int reference_faces = 0, images_used = 0;
  std::vector<cv::Mat> timing_frames;
  for (const auto& path : o.images) {
    cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) throw std::runtime_error("cannot read image " + path);
    auto gt = groundTruthBoxes(path);
    if (img.cols > o.max_width) {
      const double s = static_cast<double>(o.max_width) / img.cols;
      cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
      for (auto& b : gt)
        b = cv::Rect(int(b.x * s), int(b.y * s), int(b.width * s), int(b.height * s));
    }
    const auto refs = referenceFaces(det, img, gt);
    if (refs.empty()) continue;
    ++images_used;
    reference_faces += static_cast<int>(refs.size());
    for (std::size_t i = 0; i < angles.size(); ++i)
      scoreFrame(det, img, refs, angles[i], simulatedImuRoll(angles[i], o.noise_deg, rng),
                 per_angle[i]);
    cv::Mat small;
    cv::resize(img, small, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
    timing_frames.push_back(small);
  }
  std::vector<double> standard, compensated;
  for (const auto& c : per_angle) {
    standard.push_back(c.total ? double(c.hits_standard) / c.total : 0.0);
    compensated.push_back(c.total ? double(c.hits_compensated) / c.total : 0.0);
  }

  // --- the seed's three sequences on Megamind.avi
  nlohmann::json sequences = nlohmann::json::object();
  cv::VideoCapture cap(o.video);
  std::vector<cv::Mat> frames;
  if (cap.isOpened()) {
    cv::Mat f;
    for (int i = 0; i < o.video_frames * 3 && cap.read(f); ++i)
      if (i % 3 == 0) frames.push_back(f.clone());
  }
  if (!frames.empty()) {
    struct Seq {
      const char* name;
      bool camera_rotated, face_rotated;
    };
    for (const Seq& s : {Seq{"camera_straight_face_straight", false, false},
                         Seq{"camera_straight_face_rotated", false, true},
                         Seq{"camera_rotated_face_straight", true, false}}) {
      Counts c;
      int usable = 0;
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto refs = referenceFaces(det, frames[i], {});
        if (refs.empty()) continue;
        ++usable;
        // The rotation sweeps like a hand-held device: +-90 deg over the sequence.
        const double sweep = 90.0 * std::sin(2.0 * CV_PI * static_cast<double>(i) / frames.size());
        const double angle = (s.camera_rotated || s.face_rotated) ? sweep : 0.0;
        // A rotated face with a straight camera: the IMU sees no roll.
        const double imu_true = s.camera_rotated ? angle : 0.0;
        scoreFrame(det, frames[i], refs, angle, simulatedImuRoll(imu_true, o.noise_deg, rng), c);
      }
      sequences[s.name] = {{"frames", usable},
                           {"standard", c.total ? double(c.hits_standard) / c.total : 0.0},
                           {"compensated", c.total ? double(c.hits_compensated) / c.total : 0.0}};
    }
    for (std::size_t i = 0; i < frames.size() && i < 20; ++i) {
      cv::Mat small;
      cv::resize(frames[i], small, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
      timing_frames.push_back(small);
    }
  }

  // --- cost at 320x240, all three in one run on the same frames
  std::vector<double> t_standard, t_compensated, t_brute;
  std::uniform_real_distribution<double> any_roll(-180, 180);
  for (int rep = 0; rep < 2; ++rep) {
    for (const cv::Mat& f : timing_frames) {
      const double roll = any_roll(rng);
      cv::Matx23d warp;
      cv::Mat rotated = rotateContent(f, roll, warp);
      cv::resize(rotated, rotated, cv::Size(320, 240), 0, 0,
                 cv::INTER_AREA);  // a 320x240 device frame
      auto t0 = Clock::now();
      auto a = det.detectStandard(rotated);
      auto t1 = Clock::now();
      auto b = det.detect(rotated, roll);
      auto t2 = Clock::now();
      auto c = det.detectBruteForce(rotated, 12);
      auto t3 = Clock::now();
      (void)a;
      (void)b;
      (void)c;
      t_standard.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      t_compensated.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      t_brute.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
    }
  }
  const double ms_std = median(t_standard), ms_comp = median(t_compensated),
               ms_brute = median(t_brute);

  if (!o.plot.empty()) drawPlot(angles, standard, compensated, o.plot);

  nlohmann::json j;
  j["images"] = images_used;
  j["reference_faces"] = reference_faces;
  j["noise_deg"] = o.noise_deg;
  j["max_canvas_ratio"] = o.max_canvas_ratio;
  j["angles"] = angles;
  j["standard"] = standard;
  j["compensated"] = compensated;
  double min_comp = 1.0;
  for (double v : compensated) min_comp = std::min(min_comp, v);
  j["compensated_min"] = min_comp;
  j["sequences"] = sequences;
  j["ms_320x240"] = {{"standard", ms_std}, {"compensated", ms_comp}, {"brute_force_12", ms_brute}};
  j["cost_ratio"] = {{"compensated", ms_std > 0 ? ms_comp / ms_std : 0.0},
                     {"brute_force_12", ms_std > 0 ? ms_brute / ms_std : 0.0}};
  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf(
      "faces: %d reference faces (found upright by the standard detector) in %d images, IMU noise "
      "%.1f deg\n",
      reference_faces, images_used, o.noise_deg);
  std::printf("%8s %10s %12s\n", "angle", "standard", "compensated");
  for (std::size_t i = 0; i < angles.size(); ++i)
    std::printf("%8.0f %10.3f %12.3f\n", angles[i], standard[i], compensated[i]);
  for (auto& [name, v] : sequences.items())
    std::printf("sequence %-32s frames %3d  standard %.3f  compensated %.3f\n", name.c_str(),
                v["frames"].get<int>(), v["standard"].get<double>(),
                v["compensated"].get<double>());
  std::printf(
      "cost at 320x240 (median ms): standard %.2f  compensated %.2f (%.2fx)  brute force 12 "
      "rotations %.2f (%.2fx)\n",
      ms_std, ms_comp, ms_std > 0 ? ms_comp / ms_std : 0.0, ms_brute,
      ms_std > 0 ? ms_brute / ms_std : 0.0);
  if (!o.plot.empty()) std::printf("plot: %s\n", o.plot.c_str());
  return 0;
}

Registrar reg(
    "face",
    "ego-motion compensated face detection vs the standard detector (rotated photos, Megamind.avi)",
    [](CLI::App& app) -> Runner {
      auto o = std::make_shared<Options>();
      app.add_option("--image", o->images, "face photographs (rotated in-plane)")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--video", o->video, "a video with a face in every frame (Megamind.avi)")
          ->capture_default_str();
      app.add_option("--video-frames", o->video_frames, "frames of the video to use")
          ->capture_default_str();
      app.add_option("--step-deg", o->step_deg, "rotation step")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 180.0));
      app.add_option("--noise-deg", o->noise_deg, "simulated IMU angle noise (std)")
          ->capture_default_str();
      app.add_option("--max-width", o->max_width, "photos wider than this are scaled down")
          ->capture_default_str();
      app.add_option("--seed", o->seed, "noise seed")->capture_default_str();
      app.add_option("--max-canvas-ratio", o->max_canvas_ratio,
                     "upright canvas at most this many times the frame's pixels")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 4.0));
      app.add_option("--plot", o->plot, "write the detection-rate plot (PNG)");
      app.add_flag("--json", o->json, "print one JSON object");
      return [o] { return run(*o); };
    });

}  // namespace
}  // namespace roomcast::eval

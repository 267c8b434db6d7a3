// roomcast-eval track: the colour particle filter against OpenCV's CamShift, KCF and CSRT
// on the same frames in one run, on the synthetic classroom (every camera, enrolled from
// ground truth) or on an OTB sequence (img/*.jpg + groundtruth_rect.txt, enrolled from the
// first box), or on a folder of frames with only a start box (a smoke test).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/tracking.hpp>
#include <opencv2/video/tracking.hpp>

#include "../unit/tracking/walk_clip.hpp"
#include "eval_enrolment.hpp"
#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/person_detector.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace fs = std::filesystem;
using roomcast::tracking::Ellipse;
using roomcast::tracking::PersonDetections;
using roomcast::tracking::PersonDetector;
using roomcast::tracking::TargetModel;
using roomcast::tracking::Tracker;

namespace {

using roomcast::eval::iou;

using Clock = std::chrono::steady_clock;

cv::Rect2d boxOf(const Ellipse& e) {
  return {e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy};
}
Ellipse ellipseOf(const cv::Rect2d& b) {
  return {b.x + b.width / 2, b.y + b.height / 2, b.width / 2, b.height / 2};
}
cv::Point2d centre(const cv::Rect2d& b) {
  return {b.x + b.width / 2, b.y + b.height / 2};
}

// One tracker under test. update() returns its box (none when it reports failure) and
// whether it claims to be tracking.
class Subject {
 public:
  virtual ~Subject() = default;
  virtual void init(const cv::Mat& frame, const cv::Rect2d& box) = 0;
  virtual std::optional<cv::Rect2d> update(const cv::Mat& frame, bool& tracking) = 0;
  // What the tracker believed on the last update, for --per-frame (empty: nothing beyond the
  // box).
  virtual nlohmann::json detail() const { return nullptr; }
};

// The person detector (detector_rate_hz > 0) runs as in the worker, but inline and so
// deterministically: after the frame it is due on (at that rate on the tracker's clock, frames
// kDefaultFramePeriodS apart), around the heads of that frame's result, and its detections are
// handed to the tracker before the next frame (the worker's detector thread hands them over
// a few frames later).
class RoomcastSubject : public Subject {
 public:
  RoomcastSubject(const Tracker::Params& p, std::vector<TargetModel> models)
      : tracker_(Tracker::create(p, std::move(models))) {
    if (p.detector_rate_hz > 0) detector_ = std::make_unique<PersonDetector>(p);
  }
  void init(const cv::Mat& frame, const cv::Rect2d& box) override {
    const Ellipse e = ellipseOf(box);
    tracker_->initAround({e}, 0.1 * std::min(e.hx, e.hy));
    step(frame);
  }
  std::optional<cv::Rect2d> update(const cv::Mat& frame, bool& tracking) override {
    const auto r = step(frame);
    tracking = r.status == roomcast::tracking::TrackStatus::Tracking;
    last_ = r;
    return boxOf(r.estimate.ellipse());
  }
  // Person detector runs and their mean time (ms).
  int detectorRuns() const { return detector_runs_; }
  double detectorMs() const { return detector_runs_ ? detector_ms_ / detector_runs_ : 0.0; }
  nlohmann::json detail() const override {
    nlohmann::json rho = nlohmann::json::object();
    for (const auto& s : last_.scores) rho[s.view] = {s.rho, s.rho_smoothed, s.threshold};
    nlohmann::json hyps = nlohmann::json::array();
    for (const auto& h : last_.hypotheses) hyps.push_back({h.x, h.y, h.hx, h.hy, h.weight, h.rho});
    return {{"status", roomcast::tracking::toString(last_.status)},
            {"found_fraction", last_.found_fraction},
            {"template_ncc", last_.template_ncc},
            {"correlation_locked", last_.correlation_locked},
            {"correlation_psr", last_.correlation_psr},
            {"best_view", last_.best_view},
            {"person_evidence", last_.person_evidence},
            {"detector_evidence", last_.detector_evidence},
            {"evidence_age_s", last_.evidence_age_s},
            {"evidence_timed_out", last_.evidence_timed_out},
            {"rho", rho},
            {"hypotheses", hyps}};
  }

 private:
  roomcast::tracking::TrackResult step(const cv::Mat& frame) {
    const double t = static_cast<double>(frames_++) * Tracker::kDefaultFramePeriodS;
    roomcast::tracking::TrackResult r = tracker_->update(frame, t);
    if (detector_ && t >= next_detection_s_) {
      next_detection_s_ = t + 1.0 / tracker_->params().detector_rate_hz - 1e-9;
      PersonDetections d = detector_->detect(frame, roomcast::tracking::detectorHeads(r), t);
      detector_ms_ += d.detect_ms;
      ++detector_runs_;
      tracker_->setDetections(std::move(d));
    }
    return r;
  }

  std::unique_ptr<Tracker> tracker_;
  std::unique_ptr<PersonDetector> detector_;
  std::int64_t frames_ = 0;
  double next_detection_s_ = 0, detector_ms_ = 0;
  int detector_runs_ = 0;
  roomcast::tracking::TrackResult last_;
};

// OpenCV's camshiftdemo: hue histogram (16 bins) of the start box, masked to pixels with
// enough saturation and value; back-projection and CamShift; a collapsed window is widened.
class CamShiftSubject : public Subject {
 public:
  void init(const cv::Mat& frame, const cv::Rect2d& box) override {
    cv::Mat hsv, mask, hue;
    prepare(frame, hsv, mask, hue);
    window_ = cv::Rect(box) & cv::Rect(0, 0, frame.cols, frame.rows);
    const int channels[] = {0};
    const int size[] = {16};
    const float range[] = {0, 180};
    const float* ranges[] = {range};
    cv::Mat roi = hue(window_), mroi = mask(window_);
    cv::calcHist(&roi, 1, channels, mroi, hist_, 1, size, ranges);
    cv::normalize(hist_, hist_, 0, 255, cv::NORM_MINMAX);
  }
  std::optional<cv::Rect2d> update(const cv::Mat& frame, bool& tracking) override {
    cv::Mat hsv, mask, hue, back;
    prepare(frame, hsv, mask, hue);
    const float range[] = {0, 180};
    const float* ranges[] = {range};
    const int channels[] = {0};
    cv::calcBackProject(&hue, 1, channels, hist_, back, ranges);
    back &= mask;
    if (window_.area() <= 1) {
      const int r = (std::min(frame.cols, frame.rows) + 5) / 6;
      window_ = cv::Rect(window_.x - r, window_.y - r, 2 * r, 2 * r) &
                cv::Rect(0, 0, frame.cols, frame.rows);
    }
    const cv::RotatedRect box = cv::CamShift(
        back, window_, cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 10, 1));
    tracking = window_.area() > 1;
    if (box.size.area() <= 1) return std::nullopt;
    return cv::Rect2d(box.boundingRect2f());
  }

 private:
  static void prepare(const cv::Mat& frame, cv::Mat& hsv, cv::Mat& mask, cv::Mat& hue) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(0, 30, 10), cv::Scalar(180, 256, 256), mask);
    hue.create(hsv.size(), CV_8U);
    const int from_to[] = {0, 0};
    cv::mixChannels(&hsv, 1, &hue, 1, from_to, 1);
  }
  cv::Mat hist_;
  cv::Rect window_;
};

class OpenCvSubject : public Subject {
 public:
  explicit OpenCvSubject(cv::Ptr<cv::Tracker> t) : tracker_(std::move(t)) {}
  void init(const cv::Mat& frame, const cv::Rect2d& box) override {
    tracker_->init(frame, cv::Rect(box) & cv::Rect(0, 0, frame.cols, frame.rows));
  }
  std::optional<cv::Rect2d> update(const cv::Mat& frame, bool& tracking) override {
    cv::Rect r;
    tracking = tracker_->update(frame, r);
    if (!tracking) return std::nullopt;
    return cv::Rect2d(r);
  }

 private:
  cv::Ptr<cv::Tracker> tracker_;
};

const std::vector<std::string> kNames = {"roomcast", "camshift", "kcf", "csrt"};

std::unique_ptr<Subject> makeSubject(const std::string& name, const Tracker::Params& p,
                                     const std::vector<TargetModel>& models) {
  if (name == "roomcast") return std::make_unique<RoomcastSubject>(p, models);
  if (name == "camshift") return std::make_unique<CamShiftSubject>();
  if (name == "kcf") return std::make_unique<OpenCvSubject>(cv::TrackerKCF::create());
  return std::make_unique<OpenCvSubject>(cv::TrackerCSRT::create());
}

// Per-frame ground truth: the box, and how much of the head is visible (1 for OTB).
struct Truth {
  cv::Rect2d box;
  double visible = 1.0;
};

// Accumulated figures of one tracker over one or more sequences.
struct Score {
  int counted = 0, successes = 0;
  double centre_error_sum = 0;
  int centre_error_n = 0;
  std::vector<double> ms;
  std::vector<double> reacquire;  // frames; failures as the frames left in the sequence
  int reacquire_failures = 0;
  // True and false tracking (eval_stats.hpp), from the frame after the start on.
  std::vector<roomcast::eval::LockFrame> lock_frames;  // of the one sequence (before add())
  roomcast::eval::LockFigures lock;

  void add(const Score& o) {
    lock.add(o.lock);
    counted += o.counted;
    successes += o.successes;
    centre_error_sum += o.centre_error_sum;
    centre_error_n += o.centre_error_n;
    ms.insert(ms.end(), o.ms.begin(), o.ms.end());
    reacquire.insert(reacquire.end(), o.reacquire.begin(), o.reacquire.end());
    reacquire_failures += o.reacquire_failures;
  }
  double success() const { return counted ? static_cast<double>(successes) / counted : 0.0; }
  double centreError() const { return centre_error_n ? centre_error_sum / centre_error_n : 0.0; }
  static double median(std::vector<double> v) {
    return roomcast::eval::median(std::move(v), std::nan(""));
  }
  nlohmann::json json() const {
    nlohmann::json j;
    j["success"] = success();
    j["center_error_px"] = centreError();
    const double re = median(reacquire);
    j["reacquire_frames"] = std::isnan(re) ? nlohmann::json(nullptr) : nlohmann::json(re);
    j["reacquire_events"] = reacquire.size();
    j["reacquire_failures"] = reacquire_failures;
    j["ms_per_update"] = median(ms);
    j["frames"] = counted;
    j["tracking_on_target"] = lock.trackingOnTarget();
    j["false_tracking_fraction"] = lock.falseFraction();
    j["false_tracking_s"] = lock.falseSeconds();
    j["longest_false_lock_s"] = lock.longestFalseSeconds();
    return j;
  }
};

// Runs every tracker in lockstep over one sequence. `frame_at(i, out)` delivers frame i.
// Trackers start on `start` with the true box; success counts frames after it where the
// head is at least half visible.
// fps: the sequence's frame rate, for the lock figures' seconds.
std::map<std::string, Score> runSequence(
    int frames, int start, const std::function<void(int, cv::Mat&)>& frame_at,
    const std::vector<Truth>& truth, const Tracker::Params& params,
    const std::vector<TargetModel>& models, const std::vector<std::string>& names, double fps,
    std::ostream* per_frame = nullptr, const std::string& label = "") {
  std::map<std::string, std::unique_ptr<Subject>> subjects;
  std::map<std::string, Score> scores;
  std::map<std::string, std::optional<cv::Rect2d>> last;
  cv::Mat frame;
  frame_at(start, frame);
  for (const auto& n : names) {
    subjects[n] = makeSubject(n, params, models);
    subjects[n]->init(frame, truth[start].box);
    last[n] = truth[start].box;
  }
  // Reacquisition: after a run of fully hidden frames, from the first frame the head is at
  // least half visible again until the tracker overlaps it (IoU > 0.5) while claiming to
  // track.
  int reappeared = -1;  // frame the head came back, -1 while none is pending
  bool hidden = false;
  std::map<std::string, bool> pending;
  for (int i = start + 1; i < frames; ++i) {
    frame_at(i, frame);
    const Truth& t = truth[i];
    if (t.visible <= 0.0) {
      if (reappeared >= 0) {  // hidden again before some reacquired: failures
        for (auto& [n, p] : pending)
          if (p) {
            scores[n].reacquire.push_back(i - reappeared);
            ++scores[n].reacquire_failures;
          }
        reappeared = -1;
      }
      hidden = true;
    } else if (hidden && t.visible >= 0.5) {
      hidden = false;
      reappeared = i;
      for (const auto& n : names) pending[n] = true;
    }
    nlohmann::json row;
    if (per_frame) {
      row = {{"frame", i}, {"visible", t.visible}};
      if (!label.empty()) row["camera"] = label;
      if (t.visible > 0) row["truth"] = {t.box.x, t.box.y, t.box.width, t.box.height};
    }
    for (const auto& n : names) {
      bool tracking = false;
      const auto t0 = Clock::now();
      std::optional<cv::Rect2d> box = subjects[n]->update(frame, tracking);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      Score& s = scores[n];
      s.ms.push_back(ms);
      if (box) last[n] = box;
      roomcast::eval::LockFrame lf;
      lf.visible = t.visible > 0;
      lf.tracking = tracking && box.has_value();
      if (lf.visible && box) {
        const cv::Point2d c = centre(*box), tc = centre(t.box);
        lf.on_target =
            roomcast::eval::onTarget(c.x, c.y, tc.x, tc.y, t.box.width / 2, t.box.height / 2);
      }
      s.lock_frames.push_back(lf);
      if (t.visible >= 0.5) {
        ++s.counted;
        const double overlap = box ? iou(*box, t.box) : 0.0;
        if (overlap > 0.5) ++s.successes;
        if (last[n]) {
          const cv::Point2d d = centre(*last[n]) - centre(t.box);
          s.centre_error_sum += std::hypot(d.x, d.y);
          ++s.centre_error_n;
        }
        if (reappeared >= 0 && pending[n] && tracking && overlap > 0.5) {
          s.reacquire.push_back(i - reappeared);
          pending[n] = false;
        }
      }
      if (per_frame) {
        nlohmann::json& e = row[n];
        e["tracking"] = tracking;
        if (box) e["box"] = {box->x, box->y, box->width, box->height};
        if (box && t.visible > 0) e["iou"] = iou(*box, t.box);
        if (auto d = subjects[n]->detail(); !d.is_null()) e.update(d);
      }
    }
    if (per_frame) *per_frame << row.dump() << "\n";
  }
  if (reappeared >= 0)
    for (auto& [n, p] : pending)
      if (p) {
        scores[n].reacquire.push_back(frames - reappeared);
        ++scores[n].reacquire_failures;
      }
  for (auto& [n, s] : scores) {
    s.lock = roomcast::eval::lockFigures(s.lock_frames, fps);
    s.lock_frames.clear();
  }
  return scores;
}

void printTable(const std::string& title, const std::map<std::string, Score>& scores,
                const std::vector<std::string>& names) {
  std::cout << title << "\n"
            << std::left << std::setw(10) << "tracker" << std::right << std::setw(9) << "success"
            << std::setw(12) << "centre_px" << std::setw(11) << "reacquire" << std::setw(9)
            << "events" << std::setw(8) << "fails" << std::setw(10) << "ms/upd" << std::setw(8)
            << "frames" << std::setw(8) << "on_tgt" << std::setw(8) << "false" << std::setw(9)
            << "false_s" << std::setw(10) << "longest_s"
            << "\n";
  for (const auto& n : names) {
    const Score& s = scores.at(n);
    const double re = Score::median(s.reacquire);
    std::cout << std::left << std::setw(10) << n << std::right << std::fixed << std::setprecision(3)
              << std::setw(9) << s.success() << std::setprecision(1) << std::setw(12)
              << s.centreError() << std::setw(11)
              << (std::isnan(re) ? std::string("-") : std::to_string(static_cast<int>(re)))
              << std::setw(9) << s.reacquire.size() << std::setw(8) << s.reacquire_failures
              << std::setprecision(3) << std::setw(10) << Score::median(s.ms) << std::setw(8)
              << s.counted << std::setw(8) << s.lock.trackingOnTarget() << std::setw(8)
              << s.lock.falseFraction() << std::setprecision(1) << std::setw(9)
              << s.lock.falseSeconds() << std::setw(10) << s.lock.longestFalseSeconds() << "\n";
  }
}

nlohmann::json toJson(const std::map<std::string, Score>& scores) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [n, s] : scores) j[n] = s.json();
  return j;
}

// --param NAME=VALUE: one tracker parameter over the room file's or the defaults, for
// experiments without editing a room file: any key of the room file's tracker: section
// (docs/tracker-parameters.md), checked as there. False (and `err`) for an unknown name or a
// bad value.
bool applyParam(Tracker::Params& p, const std::string& kv, std::string& err) {
  if (roomcast::tracking::setParam(p, kv, err)) return true;
  err = "--param " + err;
  return false;
}

// OTB sequences and the walking clips are 30 fps (the lock figures' seconds).
constexpr double kOtbFps = 30.0;

// ---------------------------------------------------------------- synthetic classroom

int runScene(const std::string& config, std::uint64_t seed, int max_frames, bool json,
             const std::vector<std::string>& names, std::ostream* per_frame,
             const std::vector<std::string>& overrides) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(config);
  const roomcast::SyntheticScene scene(room, seed);
  Tracker::Params params = roomcast::tracking::paramsFromSection(room.tracker);
  for (const auto& kv : overrides) {
    std::string err;
    if (!applyParam(params, kv, err)) throw std::runtime_error(err);
  }
  const int frames = static_cast<int>(
      max_frames > 0 ? std::min<std::int64_t>(max_frames, scene.frameCount()) : scene.frameCount());
  std::vector<roomcast::SceneTruth> truth;
  for (int i = 0; i < frames; ++i) truth.push_back(scene.truth(i));

  std::map<std::string, Score> total;
  nlohmann::json per_camera = nlohmann::json::object();
  for (std::size_t c = 0; c < scene.cameras().size(); ++c) {
    const std::string id = scene.cameras()[c].id;
    // Enrol this camera's models from the frames where it sees the face front/side/back.
    std::vector<TargetModel> models;
    nlohmann::json enrolled = nlohmann::json::array();
    for (auto& e :
         roomcast::eval::enrolFromTruth(scene, truth, static_cast<int>(c), params.layout)) {
      enrolled.push_back({{"view", e.frame.view}, {"frame", e.frame.frame}});
      models.push_back(std::move(e.model));
    }
    if (models.empty()) {
      spdlog::warn("Camera {} never sees the head whole: skipped", id);
      continue;
    }
    std::vector<Truth> gt;
    int start = -1;
    for (int i = 0; i < frames; ++i) {
      const auto& ct = truth[i].cameras[c];
      Truth t;
      t.visible = std::isfinite(ct.x_px) ? ct.visible_fraction : 0.0;
      if (t.visible > 0) t.box = boxOf({ct.x_px, ct.y_px, ct.hx_px, ct.hy_px});
      if (start < 0 && t.visible >= 0.9) start = i;
      gt.push_back(t);
    }
    if (start < 0) continue;
    spdlog::info("Tracking camera {} from frame {} with {} models", id, start, models.size());
    const auto scores = runSequence(
        frames, start, [&](int i, cv::Mat& out) { scene.render(i, static_cast<int>(c), out); }, gt,
        params, models, names, scene.fps(), per_frame, id);
    if (!json) printTable("camera " + id + " (seed " + std::to_string(seed) + ")", scores, names);
    per_camera[id] = {{"trackers", toJson(scores)}, {"enrolled", enrolled}, {"start_frame", start}};
    for (const auto& [n, s] : scores) total[n].add(s);
  }
  if (json) {
    nlohmann::json out;
    out["scene"] = config;
    out["seed"] = seed;
    out["frames"] = frames;
    out["trackers"] = toJson(total);
    out["cameras"] = per_camera;
    std::cout << out.dump() << "\n";
  } else {
    printTable("all cameras (seed " + std::to_string(seed) + ")", total, names);
  }
  return 0;
}

// ---------------------------------------------------------------- walking clips

// The walking clips of tests/unit/tracking/walk_clip.hpp (issue 27 item 5): a head walking
// at `speed` box widths per frame, hidden for a second (occlusion) or walking out of the
// image for about two seconds and back (leave). Enrolled from frame 0; 30 fps.
int runWalk(const std::string& kind, double speed, int stand, bool chair_face, int seed, bool json,
            const Tracker::Params& params, const std::vector<std::string>& names,
            std::ostream* per_frame) {
  walk::Clip clip;
  clip.kind = kind == "leave" ? walk::Kind::Leave : walk::Kind::Occlusion;
  clip.speed_widths = speed;
  clip.stand_frames = stand;
  clip.chair_like_face = chair_face;
  clip.seed = seed;
  const cv::Mat bg = clip.background();
  cv::RNG rng(seed);
  const int frames = clip.frameCount();
  std::vector<Truth> gt;
  for (int i = 0; i < frames; ++i) {
    const Ellipse e = clip.head(i);
    gt.push_back({boxOf(e), clip.visible(i)});
  }
  const auto scores = runSequence(
      frames, 0, [&](int i, cv::Mat& out) { out = clip.frame(i, bg, rng); }, gt, params,
      {clip.model()}, names, kOtbFps, per_frame, kind);
  if (json) {
    nlohmann::json out;
    out["walk"] = kind;
    out["speed_widths_per_frame"] = speed;
    out["seed"] = seed;
    out["frames"] = frames;
    out["trackers"] = toJson(scores);
    std::cout << out.dump() << "\n";
  } else {
    std::ostringstream title;
    title << "walk " << kind << " at " << speed << " box widths/frame (seed " << seed << ", "
          << frames << " frames)";
    printTable(title.str(), scores, names);
  }
  return 0;
}

// ---------------------------------------------------------------- OTB and frame folders

std::vector<fs::path> imagesIn(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".jpg" || ext == ".png" || ext == ".jpeg") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// OTB ground truth: x y w h per line, separated by tabs, spaces or commas, 1-based.
std::vector<cv::Rect2d> readOtbTruth(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::vector<cv::Rect2d> out;
  std::string line;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::replace(line.begin(), line.end(), '\t', ' ');
    std::istringstream s(line);
    double x, y, w, h;
    if (s >> x >> y >> w >> h) out.emplace_back(x - 1, y - 1, w, h);
  }
  return out;
}

cv::Mat readColour(const fs::path& p) {
  cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);  // gray files become 3 channels
  if (img.empty()) throw std::runtime_error(p.string() + ": cannot read image");
  return img;
}

int runOtb(const fs::path& dir, bool json, const Tracker::Params& params,
           const std::vector<std::string>& names, std::ostream* per_frame) {
  const fs::path img_dir = fs::exists(dir / "img") ? dir / "img" : dir;
  const std::vector<fs::path> images = imagesIn(img_dir);
  const std::vector<cv::Rect2d> boxes = readOtbTruth(dir / "groundtruth_rect.txt");
  const int frames = static_cast<int>(std::min(images.size(), boxes.size()));
  if (frames < 2) throw std::runtime_error(dir.string() + ": fewer than two annotated frames");
  const cv::Mat first = readColour(images[0]);
  TargetModel front;
  if (!roomcast::tracking::makeTargetModel("front", first, ellipseOf(boxes[0]), params.layout,
                                           front))
    throw std::runtime_error("cannot enrol from the first box");
  std::vector<Truth> gt;
  for (int i = 0; i < frames; ++i) gt.push_back({boxes[i], 1.0});
  const auto scores = runSequence(
      frames, 0, [&](int i, cv::Mat& out) { out = readColour(images[i]); }, gt, params, {front},
      names, kOtbFps, per_frame);
  if (json) {
    nlohmann::json out;
    out["sequence"] = dir.string();
    out["frames"] = frames;
    out["trackers"] = toJson(scores);
    std::cout << out.dump() << "\n";
  } else {
    printTable(dir.filename().string() + " (" + std::to_string(frames) + " frames)", scores, names);
  }
  return 0;
}

// A smoke test without per-frame truth: how often each tracker claims to track, how far it
// ends from its start and how fast it is.
int runFolder(const fs::path& dir, const std::vector<double>& box_xywh, bool json,
              const Tracker::Params& params, const std::vector<std::string>& names) {
  const std::vector<fs::path> images = imagesIn(dir);
  if (images.size() < 2) throw std::runtime_error(dir.string() + ": fewer than two images");
  const cv::Rect2d box(box_xywh[0], box_xywh[1], box_xywh[2], box_xywh[3]);
  const cv::Mat first = readColour(images[0]);
  TargetModel front;
  if (!roomcast::tracking::makeTargetModel("front", first, ellipseOf(box), params.layout, front))
    throw std::runtime_error("cannot enrol from the start box");
  nlohmann::json out = nlohmann::json::object();
  for (const auto& n : names) {
    auto s = makeSubject(n, params, {front});
    s->init(first, box);
    int tracking_frames = 0;
    std::vector<double> ms;
    cv::Rect2d last = box;
    for (std::size_t i = 1; i < images.size(); ++i) {
      const cv::Mat img = readColour(images[i]);
      bool tracking = false;
      const auto t0 = Clock::now();
      auto b = s->update(img, tracking);
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      tracking_frames += tracking ? 1 : 0;
      if (b) last = *b;
    }
    out[n] = {{"tracking_fraction", static_cast<double>(tracking_frames) / (images.size() - 1)},
              {"last_box", {last.x, last.y, last.width, last.height}},
              {"ms_per_update", Score::median(ms)}};
  }
  if (json) {
    std::cout << nlohmann::json{{"folder", dir.string()}, {"trackers", out}}.dump() << "\n";
  } else {
    for (const auto& n : names)
      std::cout << std::left << std::setw(10) << n << " tracking " << std::fixed
                << std::setprecision(3) << out[n]["tracking_fraction"].get<double>()
                << "  last box " << out[n]["last_box"].dump() << "  ms/update "
                << out[n]["ms_per_update"].get<double>() << "\n";
  }
  return 0;
}

roomcast::eval::Registrar registrar(
    "track",
    "colour particle filter vs CamShift, KCF and CSRT: synthetic classroom (--scene) or OTB "
    "(--otb)",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto scene = std::make_shared<std::string>();
      auto otb = std::make_shared<std::string>();
      auto folder = std::make_shared<std::string>();
      auto box = std::make_shared<std::vector<double>>();
      auto config = std::make_shared<std::string>();
      auto seed = std::make_shared<std::uint64_t>(1);
      auto frames = std::make_shared<int>(0);
      auto json = std::make_shared<bool>(false);
      auto only = std::make_shared<std::vector<std::string>>();
      auto per_frame = std::make_shared<std::string>();
      auto walk_kind = std::make_shared<std::string>();
      auto walk_speed = std::make_shared<double>(0.3);
      auto walk_stand = std::make_shared<int>(0);
      auto walk_chair = std::make_shared<bool>(false);
      auto overrides = std::make_shared<std::vector<std::string>>();
      auto* o_scene = app.add_option("--scene", *scene, "room file of the synthetic classroom")
                          ->check(CLI::ExistingFile);
      auto* o_otb =
          app.add_option("--otb", *otb, "OTB sequence folder (img/, groundtruth_rect.txt)")
              ->check(CLI::ExistingDirectory);
      auto* o_folder = app.add_option("--frames-dir", *folder, "folder of frames, with --box")
                           ->check(CLI::ExistingDirectory);
      app.add_option("--box", *box, "start box x y w h (0-based pixels) for --frames-dir")
          ->expected(4)
          ->delimiter(',');
      app.add_option("--config", *config,
                     "room file whose tracker: section to use for --otb/--frames-dir (default: "
                     "the built-in defaults)")
          ->check(CLI::ExistingFile);
      app.add_option("--seed", *seed, "scene seed")->capture_default_str();
      app.add_option("--frames", *frames, "at most this many frames (0 = the scene's duration)");
      app.add_option("--trackers", *only, "subset of roomcast,camshift,kcf,csrt")->delimiter(',');
      app.add_flag("--json", *json, "one JSON object instead of tables");
      app.add_option("--per-frame", *per_frame,
                     "write one JSON line per frame (truth, each tracker's box, IoU, status; "
                     "roomcast's rho per model) to this file");
      app.add_option("--param", *overrides,
                     "NAME=VALUE: a key of the room file's tracker: section "
                     "(docs/tracker-parameters.md) over the room file's or the defaults "
                     "(repeatable; e.g. background_weighting=1, seed=2)");
      auto* o_walk =
          app.add_option("--walk", *walk_kind,
                         "a walking clip (tests/unit/tracking/walk_clip.hpp): occlusion (walks, "
                         "hidden 1 s, walks on) or leave (walks out at the edge ~2 s and back); "
                         "--seed is the clip's")
              ->check(CLI::IsMember({"occlusion", "leave"}));
      app.add_option("--walk-speed", *walk_speed, "the walking clip's speed, head-box widths/frame")
          ->check(CLI::Range(0.01, 2.0))
          ->capture_default_str();
      app.add_option("--walk-stand", *walk_stand,
                     "frames the walking clip's person stands before he walks")
          ->check(CLI::Range(0, 3000))
          ->capture_default_str();
      app.add_flag("--walk-chair-face", *walk_chair,
                   "the walking clip's static chair has a cushion of the face's colour (a "
                   "look-alike at rho ~0.9)");
      o_scene->excludes(o_otb)->excludes(o_folder)->excludes(o_walk);
      o_otb->excludes(o_folder)->excludes(o_walk);
      o_folder->excludes(o_walk);
      return [=]() -> int {
        std::vector<std::string> names = only->empty() ? kNames : *only;
        for (const auto& n : names)
          if (std::find(kNames.begin(), kNames.end(), n) == kNames.end()) {
            std::cerr << "roomcast-eval track: unknown tracker '" << n << "'\n";
            return 2;
          }
        Tracker::Params params;
        if (!config->empty())
          params = roomcast::tracking::paramsFromSection(roomcast::loadRoomConfig(*config).tracker);
        for (const auto& kv : *overrides) {
          std::string err;
          if (!applyParam(params, kv, err)) {
            std::cerr << "roomcast-eval track: " << err << "\n";
            return 2;
          }
        }
        std::ofstream rows;
        if (!per_frame->empty()) {
          rows.open(*per_frame);
          if (!rows) {
            std::cerr << "roomcast-eval track: cannot write " << *per_frame << "\n";
            return 2;
          }
        }
        std::ostream* out = rows.is_open() ? &rows : nullptr;
        if (!scene->empty()) return runScene(*scene, *seed, *frames, *json, names, out, *overrides);
        if (!otb->empty()) return runOtb(*otb, *json, params, names, out);
        if (!walk_kind->empty())
          return runWalk(*walk_kind, *walk_speed, *walk_stand, *walk_chair, static_cast<int>(*seed),
                         *json, params, names, out);
        if (!folder->empty()) {
          if (box->size() != 4) {
            std::cerr << "roomcast-eval track: --frames-dir needs --box x,y,w,h\n";
            return 2;
          }
          return runFolder(*folder, *box, *json, params, names);
        }
        std::cerr << "roomcast-eval track: give --scene, --otb, --walk or --frames-dir\n";
        return 2;
      };
    });

}  // namespace

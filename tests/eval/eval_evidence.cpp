// roomcast-eval evidence: what the motion evidence cue does on a real video of a fixed
// camera. A model is enrolled from one ellipse of one frame and the tracker started there, once
// with the cue and once without, in the same process: on a static spot (a chair, a dark patch)
// the lock should go to searching within evidence_warmup_s + evidence_timeout_s; on a person it
// should keep tracking. A short clip can be played forth and back (--pingpong) for a longer run
// with continuous motion. Prints the fraction of frames tracking, the first time searching
// after the start, per-update time percentiles and the evidence at the estimate.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace {

using roomcast::tracking::Ellipse;
using roomcast::tracking::TargetModel;
using roomcast::tracking::Tracker;
using roomcast::tracking::TrackResult;
using roomcast::tracking::TrackStatus;

struct Run {
  int frames = 0, tracking = 0, timed_out = 0, unavailable = 0;
  double first_searching_s = -1;  // first frame not tracking after the start
  std::vector<double> ms, evidence;
  nlohmann::json json(double fps) const {
    return {{"frames", frames},
            {"tracking_fraction", frames ? static_cast<double>(tracking) / frames : 0.0},
            {"timed_out_fraction", frames ? static_cast<double>(timed_out) / frames : 0.0},
            {"unavailable_fraction", frames ? static_cast<double>(unavailable) / frames : 0.0},
            {"first_searching_s", first_searching_s},
            {"seconds", frames / fps},
            {"ms_p50", roomcast::eval::percentile(ms, 50)},
            {"ms_p99", roomcast::eval::percentile(ms, 99)},
            {"evidence_median", roomcast::eval::percentile(evidence, 50)}};
  }
};

Run track(const std::vector<cv::Mat>& frames, const std::vector<int>& order, double fps,
          const Tracker::Params& p, const TargetModel& model, const Ellipse& start) {
  auto t = Tracker::create(p, {model});
  t->initAround({start}, 0.1 * std::min(start.hx, start.hy));
  Run run;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double time = k / fps;
    const TrackResult r = t->update(frames[order[k]], time);
    if (!r.frame_ok) continue;
    ++run.frames;
    if (k > 0) run.ms.push_back(r.update_ms);  // the first one measures the background
    const bool tracking = r.status == TrackStatus::Tracking;
    run.tracking += tracking ? 1 : 0;
    run.timed_out += r.evidence_timed_out ? 1 : 0;
    run.unavailable += r.person_evidence < 0 ? 1 : 0;
    if (r.person_evidence >= 0) run.evidence.push_back(r.person_evidence);
    if (!tracking && run.first_searching_s < 0) run.first_searching_s = time;
  }
  return run;
}

bool parseEllipse(const std::vector<double>& v, double scale, Ellipse& e) {
  if (v.size() != 4) return false;
  e = {v[0] * scale, v[1] * scale, v[2] * scale, v[3] * scale};
  return e.hx > 0 && e.hy > 0;
}

roomcast::eval::Registrar registrar(
    "evidence",
    "motion evidence on a fixed camera's video: a lock on a static spot goes to searching, one "
    "on a person keeps tracking (cue on vs off, same run)",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto video = std::make_shared<std::string>();
      auto enrol_frame = std::make_shared<int>(0);
      auto ellipse = std::make_shared<std::vector<double>>();
      auto start = std::make_shared<std::vector<double>>();
      auto scale = std::make_shared<double>(0.5);
      auto passes = std::make_shared<int>(1);
      auto fps_opt = std::make_shared<double>(0);
      auto overrides = std::make_shared<std::vector<std::string>>();
      auto json = std::make_shared<bool>(false);
      app.add_option("--video", *video, "video file of a fixed camera")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--frame", *enrol_frame, "frame the model is enrolled from (0-based)")
          ->capture_default_str();
      app.add_option("--ellipse", *ellipse,
                     "x,y,hx,hy of the enrolled ellipse, the video's own pixels")
          ->required()
          ->expected(4)
          ->delimiter(',');
      app.add_option("--start", *start,
                     "x,y,hx,hy where the tracker starts (default: the enrolled ellipse)")
          ->expected(4)
          ->delimiter(',');
      app.add_option("--scale", *scale, "frames are resized by this factor before tracking")
          ->check(CLI::Range(0.05, 1.0))
          ->capture_default_str();
      app.add_option("--pingpong", *passes,
                     "play the clip this many times, forth and back alternately (1 = once)")
          ->check(CLI::Range(1, 100))
          ->capture_default_str();
      app.add_option("--fps", *fps_opt, "frame rate (0 = the video's)")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--param", *overrides,
                     "NAME=VALUE: a tracker parameter over the defaults (repeatable; "
                     "docs/tracker-parameters.md)");
      app.add_flag("--json", *json, "one JSON object");
      return [=]() -> int {
        cv::VideoCapture cap(*video);
        if (!cap.isOpened()) {
          std::cerr << "roomcast-eval evidence: cannot open " << *video << "\n";
          return 2;
        }
        double fps = *fps_opt > 0 ? *fps_opt : cap.get(cv::CAP_PROP_FPS);
        if (!(fps > 0)) fps = 30;
        std::vector<cv::Mat> frames;
        for (cv::Mat f; cap.read(f);) {
          cv::Mat s;
          cv::resize(f, s, cv::Size(), *scale, *scale, cv::INTER_AREA);
          frames.push_back(s);
        }
        if (frames.empty() || *enrol_frame < 0 || *enrol_frame >= static_cast<int>(frames.size())) {
          std::cerr << "roomcast-eval evidence: " << *video << " has " << frames.size()
                    << " frames, no frame " << *enrol_frame << "\n";
          return 2;
        }
        Ellipse enrolled, at;
        if (!parseEllipse(*ellipse, *scale, enrolled) ||
            !parseEllipse(start->empty() ? *ellipse : *start, *scale, at)) {
          std::cerr << "roomcast-eval evidence: --ellipse/--start need x,y,hx,hy with hx, hy > 0\n";
          return 2;
        }
        Tracker::Params on;
        for (const auto& kv : *overrides) {
          std::string err;
          if (!roomcast::tracking::setParam(on, kv, err)) {
            std::cerr << "roomcast-eval evidence: --param " << err << "\n";
            return 2;
          }
        }
        TargetModel model;
        if (!roomcast::tracking::makeTargetModel("front", frames[*enrol_frame], enrolled, on.layout,
                                                 model)) {
          std::cerr << "roomcast-eval evidence: the ellipse does not fit frame " << *enrol_frame
                    << "\n";
          return 2;
        }
        // Forth, back, forth...: the turning points repeat no frame, so motion stays smooth.
        std::vector<int> order;
        const int n = static_cast<int>(frames.size());
        for (int pass = 0; pass < *passes; ++pass)
          for (int i = 0; i < n; ++i) {
            const int k = pass % 2 == 0 ? i : n - 1 - i;
            if (pass > 0 && i == 0) continue;
            order.push_back(k);
          }
        Tracker::Params off = on;
        off.motion_evidence_width_px = 0;
        const Run with = track(frames, order, fps, on, model, at);
        const Run without = track(frames, order, fps, off, model, at);
        const nlohmann::json out = {
            {"video", *video},
            {"size", {frames[0].cols, frames[0].rows}},
            {"fps", fps},
            {"evidence_timeout_s", on.evidence_timeout_s},
            {"evidence_warmup_s", on.evidence_warmup_s},
            {"cue_on", with.json(fps)},
            {"cue_off", without.json(fps)},
            {"ms_p99_ratio_on_off",
             roomcast::eval::percentile(with.ms, 99) /
                 std::max(1e-9, roomcast::eval::percentile(without.ms, 99))}};
        if (*json) {
          std::cout << out.dump() << "\n";
          return 0;
        }
        for (const char* k : {"cue_on", "cue_off"}) {
          const auto& r = out[k];
          std::cout << k << ": tracking " << r["tracking_fraction"].get<double>() << " of "
                    << r["frames"].get<int>() << " frames, first searching at "
                    << r["first_searching_s"].get<double>() << " s, timed out "
                    << r["timed_out_fraction"].get<double>() << ", evidence median "
                    << r["evidence_median"].get<double>() << ", ms p50/p99 "
                    << r["ms_p50"].get<double>() << " / " << r["ms_p99"].get<double>() << "\n";
        }
        return 0;
      };
    });

}  // namespace

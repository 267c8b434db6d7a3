// One update of the colour particle filter with the defaults (the layout cue on,
// correlation_learning_rate 0.02, the motion evidence cue at 160 px) for N = 100 / 200 / 400,
// and for N = 200 with the layout cue off, with the template cue (template_weight 1, which
// turns the layout cue off), with the motion evidence cue off and at 320 px, on 640x480 frames
// of the synthetic classroom (camera cam2, the head tracked), and OpenCV CSRT's update on the
// same frames as the baseline; the motion evidence cue alone; and the layout cue's filter alone
// (detect at one and at three scales, update); and N = 200 with the geometry cue. Each roomcast run
// reports `csrt_over_roomcast`: CSRT's time per update divided by roomcast's, both measured in this
// process.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <vector>

#include <opencv2/tracking.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/correlation_filter.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/motion_evidence.hpp"
#include "roomcast/tracking/person_detector.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace {

using namespace roomcast::tracking;

struct Clip {
  std::vector<cv::Mat> frames;
  std::vector<roomcast::CameraTruth> truth;
  TargetModel model;
  Tracker::Params params;
};

const Clip& clip() {
  static const Clip c = [] {
    Clip out;
    const auto room =
        roomcast::loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
    const roomcast::SyntheticScene scene(room, 1);
    const int cam = std::max(0, scene.cameraIndex("cam2"));
    out.params = paramsFromSection(room.tracker);
    for (int i = 0; i < 40; ++i) {
      cv::Mat f;
      scene.render(i, cam, f);
      out.frames.push_back(f);
      out.truth.push_back(scene.truth(i).cameras[cam]);
    }
    const auto& t = out.truth[0];
    makeTargetModel("front", out.frames[0], {t.x_px, t.y_px, t.hx_px, t.hy_px}, out.params.layout,
                    out.model);
    return out;
  }();
  return c;
}

cv::Rect boxOf(const roomcast::CameraTruth& t) {
  return cv::Rect(cvRound(t.x_px - t.hx_px), cvRound(t.y_px - t.hy_px), cvRound(2 * t.hx_px),
                  cvRound(2 * t.hy_px));
}

// CSRT's median update time (ms) on the clip, measured once.
double csrtMs() {
  static const double ms = [] {
    const Clip& c = clip();
    auto csrt = cv::TrackerCSRT::create();
    csrt->init(c.frames[0], boxOf(c.truth[0]));
    std::vector<double> t;
    cv::Rect r;
    for (int rep = 0; rep < 3; ++rep)
      for (std::size_t i = 1; i < c.frames.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        csrt->update(c.frames[i], r);
        t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count());
      }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  }();
  return ms;
}

// range(0) = N; range(1) = template_weight x 10 (the template cue; 0 = off, as in the room);
// range(2) = correlation_learning_rate x 100 (the layout cue; 0 = off, 2 = the default);
// range(3) = motion_evidence_width_px (the motion evidence cue; 0 = off, 160 = the default);
// range(4) = 1: the geometry cue on (cam2's calibration, the room's heads; the worker's
// setGeometry from WorkerConfig), 0: off.
void BM_RoomcastUpdate(benchmark::State& state) {
  const Clip& c = clip();
  Tracker::Params p = c.params;
  p.num_particles = static_cast<int>(state.range(0));
  if (state.range(1) > 0) p.template_weight = static_cast<double>(state.range(1)) / 10.0;
  p.correlation_learning_rate = static_cast<double>(state.range(2)) / 100.0;
  p.motion_evidence_width_px = static_cast<int>(state.range(3));
  auto tracker = Tracker::create(p, {c.model});
  if (state.range(4) > 0) {
    const auto room =
        roomcast::loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
    HeadGeometry g;
    g.head_height_m = room.epipolar.head_height_m;
    g.head_radius_m = room.epipolar.head_radius_m;
    g.floor_area_m = roomcast::floorArea(room);
    tracker->setGeometry(GeometryPrior(roomcast::cameraModel(room, *room.camera("cam2")), g));
  }
  const auto& t0 = c.truth[0];
  tracker->initAround({{t0.x_px, t0.y_px, t0.hx_px, t0.hy_px}}, 1.0);
  tracker->update(c.frames[0]);  // start-up: background statistics over the whole frame
  std::size_t i = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker->update(c.frames[i]));
    i = i + 1 < c.frames.size() ? i + 1 : 1;
  }
  // Rates over the benchmark's own (real) time: ms per update, and CSRT's ms over ours.
  state.counters["ms_per_update"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-3,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["csrt_ms"] = csrtMs();
  state.counters["csrt_over_roomcast"] = benchmark::Counter(
      csrtMs() * 1e-3 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["tracking"] = tracker->status() == TrackStatus::Tracking ? 1 : 0;
}
BENCHMARK(BM_RoomcastUpdate)
    ->ArgNames({"N", "template_x10", "correlation_x100", "evidence_px", "geometry"})
    ->Args({100, 0, 2, 160, 0})
    ->Args({200, 0, 2, 160, 0})
    ->Args({400, 0, 2, 160, 0})
    ->Args({200, 0, 0, 160, 0})
    ->Args({200, 10, 2, 160, 0})
    ->Args({200, 0, 2, 0, 0})
    ->Args({200, 0, 2, 320, 0})
    ->Args({200, 0, 2, 0, 1})
    ->Args({200, 0, 2, 160, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The layout cue alone, on the head's box: range(0) = 1 for detect() at scale 1, 3 for detect()
// at three scales, 0 for update() (learning at the truth's box).
void BM_CorrelationFilter(benchmark::State& state) {
  const Clip& c = clip();
  CorrelationFilter cf;
  auto box = [&](std::size_t i) {
    const auto& t = c.truth[i];
    return cv::Rect2d(t.x_px - t.hx_px, t.y_px - t.hy_px, 2 * t.hx_px, 2 * t.hy_px);
  };
  cf.init(c.frames[0], box(0));
  std::size_t i = 1;
  double psr = 0;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      cf.update(c.frames[i], box(i));
    } else {
      const auto d = cf.detect(c.frames[i], box(i - 1), state.range(0) == 3);
      psr += d.psr;
      benchmark::DoNotOptimize(d);
    }
    i = i + 1 < c.frames.size() ? i + 1 : 1;
  }
  if (state.range(0) != 0) state.counters["psr"] = psr / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CorrelationFilter)
    ->ArgName("scales")
    ->Arg(1)
    ->Arg(3)
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// The motion evidence cue alone (MotionEvidence::update on the 640x480 frames, then the
// evidence of 200 ellipses around the head): range(0) = the model's width in px, range(1) = 1
// with the tracked head's region frozen (two MOG2 passes), 0 without; range(2) = 0 without the
// camera-motion check by phase correlation (evidence_camera_shift_px 0), 1 with it.
void BM_MotionEvidence(benchmark::State& state) {
  const Clip& c = clip();
  Tracker::Params p = c.params;
  p.motion_evidence_width_px = static_cast<int>(state.range(0));
  if (state.range(2) == 0) p.evidence_camera_shift_px = 0;
  MotionEvidence ev(p);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const auto& t = c.truth[i];
    const Ellipse head{t.x_px, t.y_px, t.hx_px, t.hy_px};
    ev.update(c.frames[i], 1.0 / 30, state.range(1) ? std::optional<Ellipse>(head) : std::nullopt);
    for (int k = 0; k < 200; ++k)
      sum += ev.evidence({head.x + (k % 20) - 10, head.y + (k / 20) - 5, head.hx, head.hy});
    i = i + 1 < c.frames.size() ? i + 1 : 0;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_MotionEvidence)
    ->ArgNames({"width_px", "frozen", "shift"})
    ->Args({160, 0, 1})
    ->Args({160, 1, 1})
    ->Args({160, 1, 0})
    ->Args({320, 0, 1})
    ->Args({320, 1, 1})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// One person detector run (PersonDetector::detect, OpenCV's HOG) on the 640x480 frames:
// range(0) = heads searched around (the true head, then two more beside it), range(1) = the
// whole-frame width (detector_width_px, 0 = no whole-frame search). OpenCV's thread pool is
// used inside HOG: the CPU time is the benchmark's "CPU" column only for this thread, so the
// real time is reported, with the pool limited to one thread (cv::setNumThreads(1)) so it is
// the cost on one core.
void BM_PersonDetector(benchmark::State& state) {
  const Clip& c = clip();
  Tracker::Params p = c.params;
  p.detector_width_px = static_cast<int>(state.range(1));
  PersonDetector det(p);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  std::size_t i = 0, found = 0;
  for (auto _ : state) {
    const auto& t = c.truth[i];
    std::vector<Ellipse> heads;
    for (int k = 0; k < state.range(0); ++k)
      heads.push_back({t.x_px + 120.0 * k, t.y_px, t.hx_px, t.hy_px});
    found += det.detect(c.frames[i], heads, 0.0).found.size();
    i = i + 1 < c.frames.size() ? i + 1 : 0;
  }
  cv::setNumThreads(threads);
  state.counters["found_per_run"] =
      benchmark::Counter(static_cast<double>(found) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_PersonDetector)
    ->ArgNames({"heads", "width_px"})
    ->Args({1, 0})
    ->Args({3, 0})
    ->Args({0, 320})
    ->Args({3, 320})
    ->Args({0, 640})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_CsrtUpdate(benchmark::State& state) {
  const Clip& c = clip();
  auto csrt = cv::TrackerCSRT::create();
  csrt->init(c.frames[0], boxOf(c.truth[0]));
  std::size_t i = 1;
  cv::Rect r;
  for (auto _ : state) {
    benchmark::DoNotOptimize(csrt->update(c.frames[i], r));
    i = i + 1 < c.frames.size() ? i + 1 : 1;
  }
}
BENCHMARK(BM_CsrtUpdate)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

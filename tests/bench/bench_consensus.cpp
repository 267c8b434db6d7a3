// The editor's consensus per round of reports (EpipolarCoordinator::update: consensus,
// 3-D track, hints), four corner cameras, against a baseline in the same run: the point
// hint for one lost camera from three tracking ones (the triangulation the coordinator made
// before the consensus existed).
//   BM_PointHint                  baseline: hintFor() one camera from three
//   BM_Consensus/agree/cands:C    all four cameras on the head, C candidates each
//   BM_Consensus/wrong/cands:C    one on the head, three on chairs and walls (the worst case:
//                                 every pair is tried and fails late)
// Goal (issue 27): <= 1 ms per round; compare the ratio to the baseline, not the time.
#include <benchmark/benchmark.h>

#include "roomcast/editor/epipolar_coordinator.hpp"

using roomcast::CameraModel;
using roomcast::editor::EpipolarCoordinator;
using roomcast::editor::EpipolarParams;
using roomcast::editor::TrackObservation;
namespace v1 = roomcast::v1;

namespace {

std::vector<CameraModel> cornerCameras() {
  const cv::Size size(1280, 720);
  const cv::Vec3d centre(4, 3, 1.2);
  return {roomcast::lookAtCamera("a", {0.3, 0.3, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("b", {7.7, 0.3, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("c", {7.7, 5.7, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("d", {0.3, 5.7, 2.5}, centre, 70, size)};
}

TrackObservation observe(const CameraModel& c, const cv::Vec3d& X, double r, std::int64_t t) {
  TrackObservation o;
  o.camera_id = c.id;
  o.capture_time_us = t;
  o.status = v1::TRACK_STATUS_TRACKING;
  const auto p = c.project(X);
  o.x_px = p->x;
  o.y_px = p->y;
  const double z = (c.R * X + c.t)[2];
  o.hx_px = r * c.K(0, 0) / z;
  o.hy_px = r * c.K(1, 1) / z;
  o.rho = 0.9;
  return o;
}

std::vector<TrackObservation> moment(const std::vector<CameraModel>& cams, bool wrong, int cands,
                                     std::int64_t t) {
  const cv::Vec3d head{4.2, 2.6, 1.7};
  const cv::Vec3d elsewhere[] = {{2.0, 4.5, 0.6}, {1.0, 1.0, 2.6}, {6.5, 1.5, 0.1}};
  std::vector<TrackObservation> m;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    auto o = observe(cams[i], wrong && i > 0 ? elsewhere[i - 1] : head, 0.1, t);
    for (int k = 1; k < cands; ++k)  // other clusters, a head width apart
      o.hypotheses.push_back(
          {o.x_px + 3 * k * o.hx_px, o.y_px + k * o.hy_px, o.hx_px, o.hy_px, 0.2, 0.7});
    m.push_back(std::move(o));
  }
  return m;
}

void BM_PointHint(benchmark::State& state) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  auto m = moment(cams, false, 1, 0);
  m[0].status = v1::TRACK_STATUS_LOST;
  for (auto _ : state) benchmark::DoNotOptimize(coord.hintFor("a", m));
}
BENCHMARK(BM_PointHint);

void BM_Consensus(benchmark::State& state, bool wrong) {
  const auto cams = cornerCameras();
  EpipolarParams p;
  p.floor_area_m = {0, 0, 8, 6};
  EpipolarCoordinator coord(p, cams);
  const int cands = static_cast<int>(state.range(0));
  std::int64_t t = 0;
  for (int f = 0; f < 5; ++f, t += 33'333) coord.update(t, moment(cams, false, cands, t));
  for (auto _ : state) {
    state.PauseTiming();
    auto m = moment(cams, wrong, cands, t);
    state.ResumeTiming();
    benchmark::DoNotOptimize(coord.update(t, m));
    t += 33'333;
  }
}
BENCHMARK_CAPTURE(BM_Consensus, agree, false)->ArgName("cands")->Arg(1)->Arg(4);
BENCHMARK_CAPTURE(BM_Consensus, wrong, true)->ArgName("cands")->Arg(1)->Arg(4);

}  // namespace

BENCHMARK_MAIN();

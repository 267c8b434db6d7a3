// Synthetic classroom rendering speed. The live demo needs 3 cameras x 640x480 at 30 fps
// on one core, i.e. one 3-camera frame set in <= 11 ms.
//   bench_scene --benchmark_filter=FrameSet
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"

namespace {

const roomcast::SyntheticScene& scene() {
  static const roomcast::RoomConfig room =
      roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  static const roomcast::SyntheticScene s(room, 1);
  return s;
}

// One 640x480 image of one camera, frames cycling through the loop.
void BM_RenderOneImage(benchmark::State& state) {
  const auto& s = scene();
  const int camera = static_cast<int>(state.range(0));
  cv::Mat image;
  std::int64_t frame = 0;
  for (auto _ : state) {
    s.render(frame, camera, image);
    benchmark::DoNotOptimize(image.data);
    frame = (frame + 7) % s.frameCount();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderOneImage)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// A frame set: every camera's image of one frame (what the demo needs 30 times a second).
void BM_RenderFrameSet(benchmark::State& state) {
  const auto& s = scene();
  std::vector<cv::Mat> images(s.cameras().size());
  std::int64_t frame = 0;
  for (auto _ : state) {
    for (std::size_t c = 0; c < images.size(); ++c) s.render(frame, static_cast<int>(c), images[c]);
    benchmark::DoNotOptimize(images.back().data);
    frame = (frame + 7) % s.frameCount();
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameSet)->Unit(benchmark::kMillisecond);

// The same for the hard classroom (config/classroom-hard.yaml: four cameras, textures, clutter,
// motion blur = three renders of the people, JPEG round trip), per camera, so that its cost
// reads against BM_RenderFrameSet's (three cameras) in the same run.
void BM_RenderFrameSetHard(benchmark::State& state) {
  std::unique_ptr<roomcast::SyntheticScene> s;
  try {
    const roomcast::RoomConfig room =
        roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom-hard.yaml");
    s = std::make_unique<roomcast::SyntheticScene>(room, 1);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());  // e.g. opencv-doc's texture images are not installed
    return;
  }
  std::vector<cv::Mat> images(s->cameras().size());
  std::int64_t frame = 0;
  for (auto _ : state) {
    for (std::size_t c = 0; c < images.size(); ++c)
      s->render(frame, static_cast<int>(c), images[c]);
    benchmark::DoNotOptimize(images.back().data);
    frame = (frame + 7) % s->frameCount();
  }
  state.counters["cameras"] = static_cast<double>(images.size());
}
BENCHMARK(BM_RenderFrameSetHard)->Unit(benchmark::kMillisecond);

// The ground truth of one frame (all cameras).
void BM_Truth(benchmark::State& state) {
  const auto& s = scene();
  std::int64_t frame = 0;
  for (auto _ : state) {
    auto t = s.truth(frame);
    benchmark::DoNotOptimize(t);
    frame = (frame + 7) % s.frameCount();
  }
}
BENCHMARK(BM_Truth)->Unit(benchmark::kMillisecond);

// Building a scene (backgrounds of every camera, noise pool).
void BM_Construct(benchmark::State& state) {
  const roomcast::RoomConfig room =
      roomcast::loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  for (auto _ : state) {
    roomcast::SyntheticScene s(room, 5);
    benchmark::DoNotOptimize(&s);
  }
}
BENCHMARK(BM_Construct)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();

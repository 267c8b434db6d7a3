// Mouse service cost per motion vector, against a baseline in the same run: parsing the
// vector's Envelope from its wire bytes (work the editor does for every vector anyway).
//   BM_ParseEnvelope          baseline
//   BM_FilterStep             PointerFilter alone (curve + envelope + remainder)
//   BM_OnMotion/none          MouseService::onMotion with the NullInjector
//   BM_OnMotion/devnull       ... with UinputInjector whose fd is /dev/null (one write(2))
//   BM_OnMotion/xtest[_sync]  ... with XTest on $DISPLAY (XFlush / XSync); skipped without X
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/framing.hpp"
#include "roomcast/input/mouse_service.hpp"
#include "roomcast/input/uinput_injector.hpp"

using namespace roomcast::input;

namespace {

roomcast::v1::MotionVector vec(std::uint64_t i) {
  roomcast::v1::MotionVector v;
  v.set_seq(i);
  v.set_capture_time_us(static_cast<std::int64_t>(i) * 10'000);
  v.set_dx_px((i / 50) % 2 ? -4.0f : 4.0f);
  v.set_dy_px(i % 2 ? 1.0f : -1.0f);
  v.set_confidence(0.9f);
  v.set_buttons(0);
  return v;
}

// The real system calls, but the "device" is /dev/null: measures the write(2) path.
class DevNullSystem : public UinputSystem {
 public:
  int open(const std::string&, int) override { return ::open("/dev/null", O_WRONLY | O_CLOEXEC); }
  int ioctl(int, unsigned long, unsigned long) override { return 0; }
  long write(int fd, const void* d, std::size_t n) override { return ::write(fd, d, n); }
  int close(int fd) override { return ::close(fd); }
};

void BM_ParseEnvelope(benchmark::State& state) {
  roomcast::v1::Envelope env;
  *env.mutable_motion_vector() = vec(7);
  const std::string bytes = env.SerializeAsString();
  roomcast::v1::Envelope out;
  for (auto _ : state) {
    out.ParseFromString(bytes);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_ParseEnvelope);

void BM_FilterStep(benchmark::State& state) {
  PointerFilter f;
  std::uint64_t i = 0;
  for (auto _ : state) {
    ++i;
    auto out = f.step((i / 50) % 2 ? -4.0 : 4.0, 1.0, 0.01);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_FilterStep);

void onMotion(benchmark::State& state, std::unique_ptr<PointerInjector> injector) {
  if (!injector || injector->state() != PointerInjector::State::Open) {
    state.SkipWithError("injector not available");
    return;
  }
  MouseService service(MouseService::Params{}, std::move(injector));
  service.registerSession(1, "bench");
  std::uint64_t i = 0;
  for (auto _ : state) {
    const std::int64_t now = roomcast::monotonicUs();
    benchmark::DoNotOptimize(service.onMotion(1, vec(++i), now));
  }
  const auto lat = service.latency();
  state.counters["p99_us"] = lat.p99_us;
}

DevNullSystem dev_null;

void BM_OnMotionNone(benchmark::State& s) {
  onMotion(s, makeInjector("none"));
}
void BM_OnMotionDevNull(benchmark::State& s) {
  auto u = std::make_unique<UinputInjector>(UinputInjector::Params{}, dev_null);
  u->open();
  onMotion(s, std::move(u));
}
void BM_OnMotionXTest(benchmark::State& s) {
  if (!std::getenv("DISPLAY") || !haveXTest()) {
    s.SkipWithError("no $DISPLAY");
    return;
  }
  InjectorOptions o;
  o.x_sync = s.range(0) != 0;
  onMotion(s, makeInjector("xtest", o));
}
BENCHMARK(BM_OnMotionNone)->Name("BM_OnMotion/none");
BENCHMARK(BM_OnMotionDevNull)->Name("BM_OnMotion/devnull");
BENCHMARK(BM_OnMotionXTest)->Arg(0)->Name("BM_OnMotion/xtest");
BENCHMARK(BM_OnMotionXTest)->Arg(1)->Name("BM_OnMotion/xtest_sync");

}  // namespace

BENCHMARK_MAIN();

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "roomcast/input/mouse_service.hpp"

using namespace roomcast::input;
using roomcast::v1::HandheldStatus;
using roomcast::v1::MotionVector;
using Result = MouseService::MotionResult;

namespace {

// Remembers every report and the pointer state it implies.
class RecordingInjector : public PointerInjector {
 public:
  struct Log {
    std::vector<PointerReport> reports;
    long x = 0, y = 0;
    std::uint32_t buttons = 0;
    int wheel = 0;
    int fail_with = 0;
  };
  explicit RecordingInjector(Log& log) : log_(log) {}
  std::string name() const override { return "recording"; }
  int open() override {
    state_ = State::Open;
    return 0;
  }
  void close() override { state_ = State::Closed; }
  State state() const override { return state_; }
  int inject(const PointerReport& r) override {
    if (log_.fail_with) {
      state_ = State::Failed;
      return -log_.fail_with;
    }
    log_.reports.push_back(r);
    log_.x += r.dx_px;
    log_.y += r.dy_px;
    log_.wheel += r.wheel_steps;
    log_.buttons = (log_.buttons | r.press) & ~r.release;
    return 0;
  }

 private:
  Log& log_;
  State state_ = State::Closed;
};

constexpr std::int64_t kFrameUs = 10'000;  // 100 vectors/s

MouseService::Params linearParams() {
  MouseService::Params p;
  p.filter.gain = 2.0;
  p.filter.accel_exponent = 1.0;
  p.filter.max_speed_px_s = 1e6;
  p.filter.max_accel_px_s2 = 1e9;
  p.filter.invert_x = false;
  p.filter.invert_y = false;
  p.watchdog_ms = 500;
  return p;
}

MotionVector vec(std::uint64_t seq, float dx, float dy, std::uint32_t buttons = 0,
                 float wheel = 0) {
  MotionVector v;
  v.set_seq(seq);
  v.set_capture_time_us(static_cast<std::int64_t>(seq) * kFrameUs + 1);
  v.set_dx_px(dx);
  v.set_dy_px(dy);
  v.set_buttons(buttons);
  v.set_wheel(wheel);
  v.set_confidence(1.0f);
  return v;
}

struct Fixture : testing::Test {
  RecordingInjector::Log log;
  std::int64_t now = 1'000'000;
  std::unique_ptr<MouseService> service;

  void make(MouseService::Params p = linearParams()) {
    service = std::make_unique<MouseService>(p, std::make_unique<RecordingInjector>(log),
                                             [this] { return now + 250; });
  }
  // Sends `n` vectors at 100/s from session `id`, ticking like the editor does.
  void stream(SessionId id, int n, float dx, float dy, std::uint32_t buttons = 0) {
    for (int i = 0; i < n; ++i) {
      now += kFrameUs;
      service->onMotion(id, vec(static_cast<std::uint64_t>(now / kFrameUs), dx, dy, buttons), now);
      service->tick(now);
    }
  }
};

}  // namespace

TEST_F(Fixture, FirstSessionControlsOthersWaitNextTakesOver) {
  make();
  std::vector<std::pair<SessionId, HandheldStatus>> told;
  service->setStatusListener(
      [&](SessionId id, const HandheldStatus& s) { told.emplace_back(id, s); });
  auto a = service->registerSession(1, "alice");
  auto b = service->registerSession(2, "bob");
  auto c = service->registerSession(3, "carol");
  EXPECT_EQ(a.state(), HandheldStatus::STATE_CONTROLLING);
  EXPECT_EQ(a.injector(), "recording");
  EXPECT_EQ(b.state(), HandheldStatus::STATE_WAITING);
  EXPECT_THAT(b.message(), testing::HasSubstr("alice"));
  EXPECT_EQ(c.state(), HandheldStatus::STATE_WAITING);

  stream(2, 5, 10, 0);  // a waiting handheld does not move the pointer
  EXPECT_EQ(log.x, 0);
  EXPECT_EQ(service->counters().ignored_waiting, 5u);

  service->unregisterSession(1);
  EXPECT_EQ(service->controller(), std::optional<SessionId>(2));
  EXPECT_EQ(service->status(2)->state(), HandheldStatus::STATE_CONTROLLING);
  EXPECT_THAT(service->status(3)->message(), testing::HasSubstr("bob"));
  ASSERT_EQ(told.size(), 2u);  // bob controls, carol still waits (now for bob)
  EXPECT_EQ(told[0].first, 2u);
  EXPECT_EQ(told[0].second.state(), HandheldStatus::STATE_CONTROLLING);
  EXPECT_EQ(told[1].first, 3u);
  EXPECT_EQ(service->counters().handovers, 1u);

  stream(2, 5, 10, 0);
  EXPECT_EQ(log.x, 5 * 20);
  service->unregisterSession(3);  // a waiting one leaving changes nobody's status
  EXPECT_EQ(told.size(), 2u);
  EXPECT_FALSE(service->status(3).has_value());
  EXPECT_EQ(service->onMotion(3, vec(1, 1, 1), now), Result::UnknownSession);
}

TEST_F(Fixture, MovesByGainTimesMotion) {
  make();
  service->registerSession(1, "alice");
  stream(1, 50, 1.5f, -0.25f);
  EXPECT_EQ(log.x, 150);
  EXPECT_EQ(log.y, -25);
  auto c = service->counters();
  EXPECT_EQ(c.vectors, 50u);
  EXPECT_EQ(c.injected_dx_px, 150);
  EXPECT_EQ(c.injected_dy_px, -25);
}

TEST_F(Fixture, DtComesFromCaptureStamps) {
  auto p = linearParams();
  p.filter.gain = 1.0;
  p.filter.max_speed_px_s = 1000;  // 10 px per 10 ms frame
  make(p);
  service->registerSession(1, "alice", 30);
  stream(1, 20, 20, 0);  // asks for 2000 px/s
  // First vector uses the nominal 1/30 s (33 px), the rest their 10 ms capture interval.
  EXPECT_EQ(log.x, 20 + 19 * 10);
  EXPECT_EQ(service->counters().speed_clipped, 19u);
}

TEST_F(Fixture, InvalidVectorsAreRejectedAndCounted) {
  make();
  service->registerSession(1, "alice");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<MotionVector> bad = {vec(1, nan, 0), vec(2, 0, inf), vec(3, 600, 0),
                                   vec(4, 0, 0, 0, nan), vec(5, 0, 0, 0, 1000)};
  bad.push_back(vec(6, 1, 1));
  bad.back().set_confidence(2.0f);
  bad.push_back(vec(7, 1, 1));
  bad.back().set_dtheta_rad(-inf);
  for (const auto& v : bad) EXPECT_EQ(service->onMotion(1, v, now), Result::Rejected);
  EXPECT_TRUE(log.reports.empty());
  EXPECT_EQ(service->counters().rejected, bad.size());
  EXPECT_EQ(service->sessions().at(0).rejected, bad.size());
  EXPECT_EQ(service->onMotion(1, vec(8, 3, 4), now), Result::Injected);
}

TEST_F(Fixture, ButtonsPressAndReleaseOnChangeOnly) {
  make();
  service->registerSession(1, "alice");
  stream(1, 3, 0, 0, kButtonLeft);
  EXPECT_EQ(log.buttons, kButtonLeft);
  stream(1, 3, 0, 0, kButtonLeft | kButtonRight);
  stream(1, 3, 0, 0, kButtonRight);
  stream(1, 1, 0, 0, 0);
  EXPECT_EQ(log.buttons, 0u);
  // Exactly one report per change (the held frames in between had nothing to say).
  ASSERT_EQ(log.reports.size(), 4u);
  EXPECT_EQ(log.reports[0].press, kButtonLeft);
  EXPECT_EQ(log.reports[1].press, kButtonRight);
  EXPECT_EQ(log.reports[2].release, kButtonLeft);
  EXPECT_EQ(log.reports[3].release, kButtonRight);
  auto c = service->counters();
  EXPECT_EQ(c.presses, 2u);
  EXPECT_EQ(c.releases, 2u);
  // Unknown button bits are ignored.
  stream(1, 1, 0, 0, 0x80);
  EXPECT_EQ(log.buttons, 0u);
}

TEST_F(Fixture, WatchdogStopsAndReleasesAfterSilence) {
  make();
  service->registerSession(1, "alice");
  stream(1, 10, 1, 0, kButtonLeft);  // dragging
  ASSERT_EQ(log.buttons, kButtonLeft);
  const std::int64_t last = now;
  service->tick(last + 400'000);
  EXPECT_EQ(log.buttons, kButtonLeft);  // 400 ms: still within the heartbeat
  service->tick(last + 501'000);
  EXPECT_EQ(log.buttons, 0u);
  EXPECT_EQ(service->counters().watchdog_trips, 1u);
  EXPECT_EQ(service->heldButtons(), 0u);
  service->tick(last + 900'000);  // one trip per silence
  EXPECT_EQ(service->counters().watchdog_trips, 1u);
  // It resumes with the next vector (the button comes back down if still held).
  now = last + 1'000'000;
  stream(1, 2, 1, 0, kButtonLeft);
  EXPECT_EQ(log.buttons, kButtonLeft);
}

TEST_F(Fixture, LateVectorTripsTheWatchdogEvenWithoutTick) {
  auto p = linearParams();
  p.filter.max_accel_px_s2 = 30000;
  make(p);
  service->registerSession(1, "alice");
  for (int i = 0; i < 30; ++i) {
    now += kFrameUs;
    service->onMotion(1, vec(i + 1, 10, 0, kButtonLeft), now);
  }
  now += 2'000'000;  // the io thread was busy: no tick, and then a vector arrives
  service->onMotion(1, vec(1000, 0, 0, kButtonLeft), now);
  EXPECT_EQ(service->counters().watchdog_trips, 1u);
  // Released, then pressed again by the new vector; the motion restarted from rest.
  ASSERT_GE(log.reports.size(), 2u);
  EXPECT_EQ(log.reports[log.reports.size() - 2].release, kButtonLeft);
  EXPECT_EQ(log.reports.back().press, kButtonLeft);
  EXPECT_EQ(log.reports.back().dx_px, 0);
}

TEST_F(Fixture, RejectedVectorsDoNotFeedTheHeartbeat) {
  make();
  service->registerSession(1, "alice");
  stream(1, 2, 0, 0, kButtonMiddle);
  MotionVector garbage = vec(99, std::numeric_limits<float>::quiet_NaN(), 0, kButtonMiddle);
  for (int i = 0; i < 60; ++i) {
    now += kFrameUs;
    service->onMotion(1, garbage, now);
    service->tick(now);
  }
  EXPECT_EQ(log.buttons, 0u);
  EXPECT_EQ(service->counters().watchdog_trips, 1u);
}

TEST_F(Fixture, ControllerLeavingReleasesItsButtons) {
  make();
  service->registerSession(1, "alice");
  service->registerSession(2, "bob");
  stream(1, 2, 0, 0, kButtonLeft | kButtonMiddle);
  service->unregisterSession(1);
  EXPECT_EQ(log.buttons, 0u);
  stream(2, 1, 0, 0, 0);  // bob's first vector does not inherit alice's buttons
  EXPECT_EQ(log.buttons, 0u);
}

TEST_F(Fixture, LowConfidenceMovesNothingButButtonsApply) {
  auto p = linearParams();
  p.min_confidence = 0.5;
  make(p);
  service->registerSession(1, "alice");
  now += kFrameUs;
  auto v = vec(1, 10, 10, kButtonRight);
  v.set_confidence(0.2f);
  EXPECT_EQ(service->onMotion(1, v, now), Result::Injected);
  EXPECT_EQ(log.x, 0);
  EXPECT_EQ(log.buttons, kButtonRight);
}

TEST_F(Fixture, WheelStepsAccumulate) {
  make();
  service->registerSession(1, "alice");
  for (int i = 0; i < 10; ++i) {
    now += kFrameUs;
    service->onMotion(1, vec(i + 1, 0, 0, 0, 0.25f), now);
  }
  EXPECT_EQ(log.wheel, 2);  // 2.5 steps: two whole notches so far
}

TEST_F(Fixture, InjectorFailureIsCountedAndRetried) {
  make();
  service->registerSession(1, "alice");
  log.fail_with = EIO;
  stream(1, 3, 5, 0);
  auto c = service->counters();
  EXPECT_EQ(c.inject_errors, 3u);
  EXPECT_EQ(service->stateJson(now)["injector_state"], "failed");
  log.fail_with = 0;
  service->tick(now + 1'100'000);  // reopened
  EXPECT_EQ(service->stateJson(now)["injector_state"], "open");
  stream(1, 1, 5, 0);
  EXPECT_GT(log.x, 0);
}

TEST_F(Fixture, LatencyIsReceivedToInjected) {
  make();  // the clock says every injection returns 250 us after the vector was received
  service->registerSession(1, "alice");
  stream(1, 100, 3, 0);
  auto l = service->latency();
  EXPECT_EQ(l.count, 100u);
  EXPECT_DOUBLE_EQ(l.p99_us, 250);
  EXPECT_DOUBLE_EQ(l.p50_us, 250);
}

TEST_F(Fixture, StateAndMetricsShowInjectorAndCounters) {
  make();
  service->registerSession(7, "alice");
  service->registerSession(8, "bob");
  stream(7, 4, 1, 0);
  auto j = service->stateJson(now);
  EXPECT_EQ(j["injector"], "recording");
  EXPECT_EQ(j["controller"], 7);
  EXPECT_EQ(j["sessions"].size(), 2u);
  EXPECT_EQ(j["sessions"][1]["state"], "waiting");
  EXPECT_EQ(j["counters"]["vectors"], 4);
  EXPECT_EQ(j["latency_us"]["count"], 4);
  const std::string m = service->metricsText();
  EXPECT_THAT(m, testing::HasSubstr("roomcast_mouse_vectors_total 4\n"));
  EXPECT_THAT(m, testing::HasSubstr("roomcast_mouse_injector_info{injector=\"recording\""));
  EXPECT_THAT(m, testing::HasSubstr("roomcast_mouse_watchdog_trips_total 0\n"));
}

TEST(MouseServiceConfig, FromConfigUsesTheRoomFile) {
  auto room = roomcast::parseRoomConfig(
      "cameras:\n  - id: a\nmouse:\n  watchdog_ms: 300\n  gain: 2\n  reject_vector_px: 64\n"
      "  max_clicks_per_s: 4\n  max_wheel_steps_per_s: 12\n",
      "room.yaml");
  auto p = MouseService::Params::fromConfig(room.mouse);
  EXPECT_EQ(p.max_clicks_per_s, 4);
  EXPECT_EQ(p.max_wheel_steps_per_s, 12);
  EXPECT_EQ(p.watchdog_ms, 300);
  EXPECT_EQ(p.filter.gain, 2);
  EXPECT_EQ(p.reject_vector_px, 64);
}

// The room's envelope (max_speed_px_s 4000, the default curve) and a handheld that stamps each
// vector 0.5 s after the previous one (within the watchdog, so the filter believes a 0.5 s
// frame interval and lets each vector move 2000 px) while sending 1000 vectors per editor
// second: the pointer still moves at most max_speed_px_s per editor second (plus the
// speed_burst_s bucket), not thousands of pixels per vector.
TEST_F(Fixture, StampingEachVectorHalfASecondLaterStaysUnderTheSpeedBound) {
  MouseService::Params p;
  p.filter.invert_x = false;
  make(p);
  service->registerSession(1, "mallory");
  const std::int64_t start = now;
  for (int i = 0; i < 2000; ++i) {
    now += 1000;  // 1 ms of editor time
    MotionVector v = vec(static_cast<std::uint64_t>(i + 1), 400, 0);
    v.set_capture_time_us(1 + static_cast<std::int64_t>(i) * 500'000);
    service->onMotion(1, v, now);
    service->tick(now);
  }
  const double seconds = static_cast<double>(now - start) * 1e-6;  // 2 s
  const double bound = p.filter.max_speed_px_s * (seconds + p.speed_burst_s);
  EXPECT_LE(static_cast<double>(log.x), bound);
  EXPECT_GE(static_cast<double>(log.x), 0.9 * p.filter.max_speed_px_s * seconds);  // still moves
  EXPECT_GT(service->counters().wall_speed_limited, 1000u);
  EXPECT_EQ(service->counters().watchdog_trips, 0u);
}

// Normal use: 30 vectors per second stamped 33 ms apart, at the envelope's top speed, some
// arriving in bunches of three (network jitter): the bound per editor second never cuts them.
TEST_F(Fixture, NormalUseAt30FpsIsNotCutByTheBoundPerEditorSecond) {
  MouseService::Params p;
  p.filter.invert_x = false;
  make(p);
  service->registerSession(1, "alice");
  constexpr std::int64_t kPeriodUs = 33'333;
  const std::int64_t t0 = now;
  for (int i = 0; i < 300; ++i) {
    // Vectors 3k, 3k+1, 3k+2 arrive together when the third is due (every 100 ms).
    now = t0 + (i / 3 * 3 + 2) * kPeriodUs + (i % 3) * 100;
    MotionVector v = vec(static_cast<std::uint64_t>(i + 1), 40, 0);  // 1200 cam px/s: clipped
    v.set_capture_time_us(1 + static_cast<std::int64_t>(i) * kPeriodUs);
    service->onMotion(1, v, now);
    service->tick(now);
  }
  EXPECT_EQ(service->counters().wall_speed_limited, 0u);
  EXPECT_GT(service->counters().speed_clipped, 250u);  // the per-vector envelope still applies
  // 300 vectors of 1/30 s at 4000 px/s (less the first ones' acceleration from rest).
  EXPECT_NEAR(static_cast<double>(log.x), 4000.0 * 10, 400);
}

// A handheld toggling the left button on every vector, 1000 vectors per editor second for 2 s:
// at most max_clicks_per_s presses per second (plus half a second of burst) reach the pointer,
// the rest are counted. Every press injected is released again (no button left down).
TEST_F(Fixture, ClicksAreLimitedPerEditorSecond) {
  MouseService::Params p = linearParams();
  make(p);
  service->registerSession(1, "mallory");
  for (int i = 0; i < 2000; ++i) {
    now += 1000;
    service->onMotion(1, vec(static_cast<std::uint64_t>(i + 1), 0, 0, i % 2 ? 0 : kButtonLeft),
                      now);
  }
  const auto c = service->counters();
  EXPECT_LE(c.presses, static_cast<std::uint64_t>(p.max_clicks_per_s * (2.0 + 0.5)));
  EXPECT_GE(c.presses, static_cast<std::uint64_t>(p.max_clicks_per_s * 2.0) - 1);
  EXPECT_GT(c.clicks_refused, 900u);
  EXPECT_EQ(log.buttons, 0u);
  // A person's double click a second later goes through whole.
  now += 1'000'000;
  const std::uint64_t before = service->counters().presses;
  for (std::uint32_t b : {std::uint32_t{kButtonLeft}, 0u, std::uint32_t{kButtonLeft}, 0u}) {
    now += 80'000;
    service->onMotion(1, vec(5000, 0, 0, b), now);
  }
  EXPECT_EQ(service->counters().presses, before + 2);
}

// Wheel: 10 steps per vector at 100 vectors per editor second for 2 s is cut to
// max_wheel_steps_per_s (plus half a second of burst); a person's scrolling is not.
TEST_F(Fixture, WheelStepsAreLimitedPerEditorSecond) {
  MouseService::Params p = linearParams();
  make(p);
  service->registerSession(1, "mallory");
  for (int i = 0; i < 200; ++i) {
    now += kFrameUs;
    service->onMotion(1, vec(static_cast<std::uint64_t>(i + 1), 0, 0, 0, -10.0f), now);
  }
  EXPECT_GE(log.wheel, -static_cast<int>(p.max_wheel_steps_per_s * (2.0 + 0.5)));
  EXPECT_LE(log.wheel, -static_cast<int>(p.max_wheel_steps_per_s * 2.0) + 1);
  EXPECT_EQ(service->counters().wheel_steps_refused,
            2000u - static_cast<std::uint64_t>(-log.wheel));
  now += 1'000'000;
  log.wheel = 0;
  for (int i = 0; i < 30; ++i) {  // a second of scrolling at 30 vectors/s, half a step each
    now += 33'333;
    service->onMotion(1, vec(static_cast<std::uint64_t>(300 + i), 0, 0, 0, 0.5f), now);
  }
  EXPECT_EQ(log.wheel, 15);
}

#pragma once
// MouseService: the editor's virtual mouse. Handheld sessions register by id; the first one
// controls the pointer, later ones wait in registration order and the next takes over when
// the controller leaves (HandheldStatus for each session, pushed to a listener on every
// change). onMotion() validates a MotionVector (non-finite or absurd values are rejected and
// counted), applies the controller's button state (press/release on change), runs the
// PointerFilter (curve + safety envelope) and hands one report to the PointerInjector. The
// filter's per-vector limits take the vector's frame interval from the handheld's capture
// stamps; on top of them, three RateBucket's on the editor's own monotonic clock (the
// received_us the editor stamps) bound what any handheld can do per editor second, whatever
// it stamps and however fast it sends: the pointer's path (max_speed_px_s, with a burst of
// speed_burst_s), button presses (max_clicks_per_s) and wheel steps (max_wheel_steps_per_s,
// both with half a second of burst). Motion beyond the path bound is cut, a press beyond the
// click rate is held back (the button goes down once the bucket allows, if still held), wheel
// steps beyond the rate are dropped; each is counted.
// tick() is the heartbeat watchdog: a controller silent for watchdog_ms has its motion
// stopped and every held button released. Counters, session list and the "vector received ->
// injected" latency feed /api/state and /metrics. No sockets, no threads of its own: the
// editor's io thread calls onMotion()/tick()/register...; every method takes an internal
// mutex, so the HTTP thread may read stateJson()/metricsText() concurrently. The status
// listener is called on the calling thread, after the mutex is released.
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/input/latency_recorder.hpp"
#include "roomcast/input/pointer_filter.hpp"
#include "roomcast/input/pointer_injector.hpp"
#include "roomcast/input/rate_bucket.hpp"

namespace roomcast::input {

using SessionId = std::uint64_t;

class MouseService {
 public:
  struct Params {
    PointerFilter::Params filter;
    double watchdog_ms = 500.0;
    double reject_vector_px = 500.0;
    double reject_wheel_steps = 50.0;
    double min_confidence = 0.0;
    double default_fps = 30.0;            // frame period assumed when a vector carries no usable dt
    double max_clicks_per_s = 10.0;       // button presses per editor second
    double max_wheel_steps_per_s = 30.0;  // wheel steps per editor second
    double speed_burst_s = 0.25;          // the path bucket holds max_speed_px_s * this many pixels

    static Params fromConfig(const MouseSection& mouse);
  };

  enum class Role { Controlling, Waiting };

  enum class MotionResult {
    Injected,        // a report went to the injector
    Nothing,         // valid, but nothing to inject this time (sub-pixel, no change)
    Waiting,         // the session does not control the pointer; ignored
    Rejected,        // invalid vector; counted, ignored, does not feed the watchdog
    UnknownSession,  // not registered
    InjectorError,   // the injector failed; counted, logged once per outage
  };

  struct Counters {
    std::uint64_t vectors = 0;  // received from registered sessions
    std::uint64_t rejected = 0;
    std::uint64_t ignored_waiting = 0;
    std::uint64_t injected = 0;  // reports handed to the injector successfully
    std::uint64_t inject_errors = 0;
    std::uint64_t watchdog_trips = 0;
    std::uint64_t speed_clipped = 0;
    std::uint64_t accel_clipped = 0;
    std::uint64_t wall_speed_limited = 0;   // vectors whose motion the per-second bound cut
    std::uint64_t clicks_refused = 0;       // presses held back by max_clicks_per_s
    std::uint64_t wheel_steps_refused = 0;  // wheel steps dropped by max_wheel_steps_per_s
    std::uint64_t presses = 0;
    std::uint64_t releases = 0;
    std::uint64_t handovers = 0;      // control passed to a waiting session
    std::int64_t injected_dx_px = 0;  // sum of injected motion
    std::int64_t injected_dy_px = 0;
  };

  struct SessionInfo {
    SessionId id = 0;
    std::string name;
    Role role = Role::Waiting;
    std::uint64_t vectors = 0;
    std::uint64_t rejected = 0;
    std::int64_t last_vector_us = 0;  // monotonic receive time of its last valid vector; 0 never
  };

  using StatusListener = std::function<void(SessionId, const roomcast::v1::HandheldStatus&)>;
  using ClockFn = std::function<std::int64_t()>;  // monotonic microseconds

  // Takes an opened injector (makeInjector()); clock stamps "injected" (default monotonicUs).
  MouseService(Params params, std::unique_ptr<PointerInjector> injector, ClockFn clock = {});
  ~MouseService();  // releases held buttons
  MouseService(const MouseService&) = delete;
  MouseService& operator=(const MouseService&) = delete;

  // Called with the new status of every session whose status changed because of another
  // session (handover); the editor forwards it as HandheldStatus.
  void setStatusListener(StatusListener listener);

  // Registers a handheld (after its HandheldHello); returns the status to send it. fps: the
  // hello's frame rate (0 = unknown). Registering a known id returns its current status.
  roomcast::v1::HandheldStatus registerSession(SessionId id, const std::string& name,
                                               double fps = 0);
  // The session left (socket closed). The controller's buttons are released first.
  void unregisterSession(SessionId id);
  std::optional<roomcast::v1::HandheldStatus> status(SessionId id) const;

  // One vector from session `id`, received at `received_us` (monotonic µs, stamped as soon
  // as the frame was read). Latency is measured from received_us to the injector's return.
  MotionResult onMotion(SessionId id, const roomcast::v1::MotionVector& vector,
                        std::int64_t received_us);
  // Watchdog; call every ~50 ms and whenever convenient (cheap). Also retries a failed
  // injector once per second.
  void tick(std::int64_t now_us);

  Counters counters() const;
  LatencySummary latency() const;
  std::vector<SessionInfo> sessions() const;
  std::optional<SessionId> controller() const;
  std::uint32_t heldButtons() const;
  std::string injectorName() const;

  // {"injector": ..., "controller": ..., "sessions": [...], "counters": {...}, "latency_us": {...}}
  nlohmann::json stateJson(std::int64_t now_us) const;
  // Prometheus text exposition lines (roomcast_mouse_*), to append to /metrics.
  std::string metricsText() const;

 private:
  struct Session {
    SessionId id;
    std::string name;
    double fps;
    std::uint64_t vectors = 0;
    std::uint64_t rejected = 0;
    std::int64_t last_vector_us = 0;
    std::int64_t last_capture_us = 0;
    bool have_capture = false;
  };
  using Notification = std::pair<SessionId, roomcast::v1::HandheldStatus>;

  Session* find(SessionId id);
  const Session* find(SessionId id) const;
  roomcast::v1::HandheldStatus statusLocked(const Session& s) const;
  const char* rejectReason(const roomcast::v1::MotionVector& v) const;
  double frameDtSeconds(Session& s, const roomcast::v1::MotionVector& v, std::int64_t received_us);
  void stopLocked();  // stop motion, release every held button
  bool injectLocked(const PointerReport& report);
  void checkWatchdogLocked(std::int64_t now_us);
  void notify(std::vector<Notification>& pending);

  Params params_;
  std::unique_ptr<PointerInjector> injector_;
  ClockFn clock_;
  PointerFilter filter_;
  RateBucket path_px_;               // pointer path length, screen px
  RateBucket clicks_;                // button presses
  RateBucket wheel_steps_;           // wheel steps
  std::uint32_t press_refused_ = 0;  // buttons whose press is held back (counted once)
  mutable std::mutex mutex_;
  StatusListener listener_;

  std::deque<Session> sessions_;  // registration order; the front one controls
  std::uint32_t held_ = 0;        // buttons pressed through the injector
  double wheel_remainder_ = 0;
  bool active_ = false;  // controller sent a valid vector since the last stop
  std::int64_t last_valid_us_ = 0;
  std::int64_t last_reopen_us_ = 0;
  bool injector_failed_logged_ = false;
  Counters counters_;
  LatencyRecorder latency_;
};

const char* toString(MouseService::MotionResult result);

}  // namespace roomcast::input

#include "roomcast/input/mouse_service.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>

#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"

namespace roomcast::input {

namespace {

using roomcast::v1::HandheldStatus;
using roomcast::v1::MotionVector;

constexpr std::int64_t kReopenIntervalUs = 1'000'000;  // retry a failed injector this often

std::string buttonNames(std::uint32_t b) {
  std::string s;
  auto add = [&](std::uint32_t bit, const char* n) {
    if (b & bit) s += (s.empty() ? "" : "+") + std::string(n);
  };
  add(kButtonLeft, "left");
  add(kButtonRight, "right");
  add(kButtonMiddle, "middle");
  return s.empty() ? "none" : s;
}

const char* stateName(PointerInjector::State s) {
  switch (s) {
    case PointerInjector::State::Open:
      return "open";
    case PointerInjector::State::Closed:
      return "closed";
    case PointerInjector::State::Failed:
      return "failed";
  }
  return "?";
}

}  // namespace

const char* toString(MouseService::MotionResult r) {
  switch (r) {
    case MouseService::MotionResult::Injected:
      return "injected";
    case MouseService::MotionResult::Nothing:
      return "nothing";
    case MouseService::MotionResult::Waiting:
      return "waiting";
    case MouseService::MotionResult::Rejected:
      return "rejected";
    case MouseService::MotionResult::UnknownSession:
      return "unknown-session";
    case MouseService::MotionResult::InjectorError:
      return "injector-error";
  }
  return "?";
}

MouseService::Params MouseService::Params::fromConfig(const MouseSection& m) {
  Params p;
  p.filter = PointerFilter::Params::fromConfig(m);
  p.watchdog_ms = m.watchdog_ms;
  p.reject_vector_px = m.reject_vector_px;
  p.reject_wheel_steps = m.reject_wheel_steps;
  p.min_confidence = m.min_confidence;
  p.max_clicks_per_s = m.max_clicks_per_s;
  p.max_wheel_steps_per_s = m.max_wheel_steps_per_s;
  return p;
}

MouseService::MouseService(Params params, std::unique_ptr<PointerInjector> injector, ClockFn clock)
    : params_(params),
      injector_(injector ? std::move(injector) : std::make_unique<NullInjector>()),
      clock_(clock ? std::move(clock) : ClockFn(&monotonicUs)),
      filter_(params.filter),
      path_px_(params.filter.max_speed_px_s,
               params.filter.max_speed_px_s * std::max(params.speed_burst_s, 0.0)),
      clicks_(params.max_clicks_per_s, std::max(1.0, params.max_clicks_per_s * 0.5)),
      wheel_steps_(params.max_wheel_steps_per_s,
                   std::max(1.0, params.max_wheel_steps_per_s * 0.5)) {
  if (injector_->state() == PointerInjector::State::Closed) injector_->open();
}

MouseService::~MouseService() {
  std::lock_guard lock(mutex_);
  stopLocked();
}

void MouseService::setStatusListener(StatusListener listener) {
  std::lock_guard lock(mutex_);
  listener_ = std::move(listener);
}

MouseService::Session* MouseService::find(SessionId id) {
  for (auto& s : sessions_)
    if (s.id == id) return &s;
  return nullptr;
}

const MouseService::Session* MouseService::find(SessionId id) const {
  for (const auto& s : sessions_)
    if (s.id == id) return &s;
  return nullptr;
}

HandheldStatus MouseService::statusLocked(const Session& s) const {
  HandheldStatus st;
  st.set_injector(injector_->name());
  if (&s == &sessions_.front()) {
    st.set_state(HandheldStatus::STATE_CONTROLLING);
    st.set_message("you control the pointer (" + injector_->name() + ")");
  } else {
    st.set_state(HandheldStatus::STATE_WAITING);
    st.set_message("waiting: '" + sessions_.front().name + "' controls the pointer");
  }
  return st;
}

HandheldStatus MouseService::registerSession(SessionId id, const std::string& name, double fps) {
  std::lock_guard lock(mutex_);
  if (const Session* s = find(id)) {
    spdlog::warn("Handheld session {} ('{}') registered twice, keeping its place", id, s->name);
    return statusLocked(*s);
  }
  sessions_.push_back(Session{id, name.empty() ? "handheld " + std::to_string(id) : name,
                              fps > 0 && std::isfinite(fps) ? fps : params_.default_fps});
  const Session& s = sessions_.back();
  if (sessions_.size() == 1) {
    active_ = false;
    filter_.reset();
    spdlog::info("Handheld '{}' (session {}) controls the pointer via {}", s.name, id,
                 injector_->name());
  } else {
    spdlog::info("Handheld '{}' (session {}) waits: '{}' controls the pointer", s.name, id,
                 sessions_.front().name);
  }
  return statusLocked(s);
}

void MouseService::unregisterSession(SessionId id) {
  std::vector<Notification> pending;
  {
    std::lock_guard lock(mutex_);
    auto it = std::find_if(sessions_.begin(), sessions_.end(),
                           [&](const Session& s) { return s.id == id; });
    if (it == sessions_.end()) return;
    const bool was_controller = it == sessions_.begin();
    const std::string name = it->name;
    if (was_controller) stopLocked();
    sessions_.erase(it);
    if (!was_controller) {
      spdlog::info("Handheld '{}' (session {}) left the waiting list", name, id);
    } else if (sessions_.empty()) {
      spdlog::info("Handheld '{}' (session {}) left, pointer idle until a handheld connects", name,
                   id);
    } else {
      ++counters_.handovers;
      active_ = false;
      sessions_.front().have_capture = false;
      spdlog::info("Handheld '{}' (session {}) left, '{}' (session {}) now controls the pointer",
                   name, id, sessions_.front().name, sessions_.front().id);
      for (const Session& s : sessions_) pending.emplace_back(s.id, statusLocked(s));
    }
  }
  notify(pending);
}

void MouseService::notify(std::vector<Notification>& pending) {
  StatusListener listener;
  {
    std::lock_guard lock(mutex_);
    listener = listener_;
  }
  if (!listener) return;
  for (const auto& [id, st] : pending) listener(id, st);
}

std::optional<HandheldStatus> MouseService::status(SessionId id) const {
  std::lock_guard lock(mutex_);
  const Session* s = find(id);
  if (!s) return std::nullopt;
  return statusLocked(*s);
}

const char* MouseService::rejectReason(const MotionVector& v) const {
  if (!std::isfinite(v.dx_px()) || !std::isfinite(v.dy_px())) return "non-finite motion";
  if (!std::isfinite(v.wheel())) return "non-finite wheel";
  if (!std::isfinite(v.dtheta_rad())) return "non-finite rotation";
  if (!std::isfinite(v.confidence()) || v.confidence() < 0.f || v.confidence() > 1.f)
    return "confidence outside [0, 1]";
  if (std::hypot(double(v.dx_px()), double(v.dy_px())) > params_.reject_vector_px)
    return "motion longer than reject_vector_px";
  if (std::fabs(v.wheel()) > params_.reject_wheel_steps) return "wheel beyond reject_wheel_steps";
  return nullptr;
}

double MouseService::frameDtSeconds(Session& s, const MotionVector& v, std::int64_t received_us) {
  const double watchdog_s = params_.watchdog_ms * 1e-3;
  double dt = 0;
  // The handheld's capture stamps give the true frame interval (network jitter does not
  // distort the speed); after a gap, a restart or a clock jump the nominal period is used.
  if (s.have_capture && active_) {
    const double d = static_cast<double>(v.capture_time_us() - s.last_capture_us) * 1e-6;
    if (d > 0 && d <= watchdog_s) dt = d;
  }
  if (dt == 0 && active_ && last_valid_us_ > 0) {
    const double d = static_cast<double>(received_us - last_valid_us_) * 1e-6;
    if (d > 0 && d <= watchdog_s && v.capture_time_us() == 0) dt = d;
  }
  if (dt == 0) dt = 1.0 / s.fps;
  s.last_capture_us = v.capture_time_us();
  s.have_capture = v.capture_time_us() != 0;
  return std::clamp(dt, 1e-3, watchdog_s);
}

MouseService::MotionResult MouseService::onMotion(SessionId id, const MotionVector& v,
                                                  std::int64_t received_us) {
  std::lock_guard lock(mutex_);
  Session* s = find(id);
  if (!s) return MotionResult::UnknownSession;
  ++counters_.vectors;
  ++s->vectors;

  if (const char* reason = rejectReason(v)) {
    ++counters_.rejected;
    ++s->rejected;
    // One line for the first rejection of a session, then one per 1000.
    if (s->rejected == 1 || s->rejected % 1000 == 0)
      spdlog::warn(
          "Rejected motion vector seq {} from handheld '{}': {} (dx {} dy {} wheel {}), "
          "{} rejected so far, ignoring it",
          v.seq(), s->name, reason, v.dx_px(), v.dy_px(), v.wheel(), s->rejected);
    return MotionResult::Rejected;
  }

  if (s != &sessions_.front()) {
    ++counters_.ignored_waiting;
    s->last_vector_us = received_us;
    return MotionResult::Waiting;
  }

  checkWatchdogLocked(received_us);
  const double dt = frameDtSeconds(*s, v, received_us);
  s->last_vector_us = received_us;
  last_valid_us_ = received_us;
  if (!active_) spdlog::debug("Handheld '{}' started sending motion, pointer follows", s->name);
  active_ = true;

  PointerReport report;
  const std::uint32_t want = v.buttons() & kAllButtons;
  report.press = want & ~held_;
  report.release = held_ & ~want;  // releasing is always allowed
  press_refused_ &= want;          // released before it went down: that press is gone
  if (report.press) {
    // Presses per editor second: the ones beyond the bucket wait for a later vector.
    int allowed = clicks_.takeWhole(std::popcount(report.press), received_us);
    for (std::uint32_t bit = 1; bit <= kAllButtons; bit <<= 1) {
      if (!(report.press & bit)) continue;
      if (allowed > 0) {
        --allowed;
        press_refused_ &= ~bit;
        continue;
      }
      report.press &= ~bit;
      if (!(press_refused_ & bit)) ++counters_.clicks_refused;
      press_refused_ |= bit;
    }
  }

  PointerFilter::Output out;
  if (v.confidence() >= params_.min_confidence) {
    out = filter_.step(v.dx_px(), v.dy_px(), dt);
  } else {
    out = filter_.step(0, 0, dt);  // distrusted frame: the hand is taken to be still
  }
  report.dx_px = out.dx_px;
  report.dy_px = out.dy_px;
  counters_.speed_clipped += out.speed_clipped;
  counters_.accel_clipped += out.accel_clipped;
  // The path per editor second: the filter trusts the handheld's frame interval, this does not
  // (a handheld stamping each vector 0.5 s later while sending fast gets max_speed_px_s anyway).
  if (const double len = std::hypot(report.dx_px, report.dy_px); len > 0) {
    const double avail = path_px_.available(received_us);
    if (len > avail) {
      const double k = avail / len;
      report.dx_px = static_cast<int>(std::trunc(report.dx_px * k));
      report.dy_px = static_cast<int>(std::trunc(report.dy_px * k));
      ++counters_.wall_speed_limited;
    }
    path_px_.take(std::hypot(report.dx_px, report.dy_px));
  }

  wheel_remainder_ += v.wheel();
  const double steps = std::trunc(wheel_remainder_);
  wheel_remainder_ -= steps;
  const int want_steps = static_cast<int>(std::fabs(steps));
  const int allowed_steps = wheel_steps_.takeWhole(want_steps, received_us);
  counters_.wheel_steps_refused += static_cast<std::uint64_t>(want_steps - allowed_steps);
  report.wheel_steps = steps < 0 ? -allowed_steps : allowed_steps;

  if (report.empty()) return MotionResult::Nothing;
  if (!injectLocked(report)) return MotionResult::InjectorError;
  held_ = (held_ | report.press) & ~report.release;
  counters_.presses += std::popcount(report.press);
  counters_.releases += std::popcount(report.release);
  if (report.press || report.release)
    spdlog::debug("Handheld '{}' buttons now {}", s->name, buttonNames(held_));
  latency_.record(static_cast<double>(clock_() - received_us));
  return MotionResult::Injected;
}

bool MouseService::injectLocked(const PointerReport& report) {
  const int ret = injector_->inject(report);
  if (ret == 0) {
    ++counters_.injected;
    counters_.injected_dx_px += report.dx_px;
    counters_.injected_dy_px += report.dy_px;
    if (injector_failed_logged_) {
      spdlog::info("Pointer injector {} works again: {}", injector_->name(), injector_->describe());
      injector_failed_logged_ = false;
    }
    return true;
  }
  ++counters_.inject_errors;
  if (!injector_failed_logged_) {
    spdlog::error("Pointer injector {} failed: {}, motion is dropped, reopening it every {} s",
                  injector_->name(), injector_->describe(), kReopenIntervalUs / 1'000'000);
    injector_failed_logged_ = true;
  }
  return false;
}

void MouseService::stopLocked() {
  filter_.reset();
  wheel_remainder_ = 0;
  active_ = false;
  if (held_) {
    const std::uint32_t held = held_;
    if (injectLocked(PointerReport{0, 0, 0, 0, held})) counters_.releases += std::popcount(held);
    // Even when the injector failed, its device is gone or will be recreated without them.
    held_ = 0;
  }
}

void MouseService::checkWatchdogLocked(std::int64_t now_us) {
  if (!active_ || sessions_.empty()) return;
  const double silent_ms = static_cast<double>(now_us - last_valid_us_) * 1e-3;
  if (silent_ms <= params_.watchdog_ms) return;
  const std::uint32_t held = held_;
  stopLocked();
  ++counters_.watchdog_trips;
  spdlog::warn(
      "Handheld '{}' silent for {:.0f} ms (watchdog {} ms): pointer stopped, buttons "
      "released ({}), resuming on its next vector",
      sessions_.front().name, silent_ms, params_.watchdog_ms, buttonNames(held));
}

void MouseService::tick(std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  checkWatchdogLocked(now_us);
  if (injector_->state() == PointerInjector::State::Failed &&
      now_us - last_reopen_us_ >= kReopenIntervalUs) {
    last_reopen_us_ = now_us;
    injector_->close();
    if (injector_->open() == 0) {
      held_ = 0;  // a recreated device starts with every button up
      spdlog::info("Pointer injector {} reopened: {}", injector_->name(), injector_->describe());
    }
  }
}

MouseService::Counters MouseService::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

LatencySummary MouseService::latency() const {
  std::lock_guard lock(mutex_);
  return latency_.summary();
}

std::vector<MouseService::SessionInfo> MouseService::sessions() const {
  std::lock_guard lock(mutex_);
  std::vector<SessionInfo> out;
  for (const Session& s : sessions_)
    out.push_back({s.id, s.name, &s == &sessions_.front() ? Role::Controlling : Role::Waiting,
                   s.vectors, s.rejected, s.last_vector_us});
  return out;
}

std::optional<SessionId> MouseService::controller() const {
  std::lock_guard lock(mutex_);
  if (sessions_.empty()) return std::nullopt;
  return sessions_.front().id;
}

std::uint32_t MouseService::heldButtons() const {
  std::lock_guard lock(mutex_);
  return held_;
}

std::string MouseService::injectorName() const {
  std::lock_guard lock(mutex_);
  return injector_->name();
}

nlohmann::json MouseService::stateJson(std::int64_t now_us) const {
  std::lock_guard lock(mutex_);
  nlohmann::json j;
  j["injector"] = injector_->name();
  j["injector_detail"] = injector_->describe();
  j["injector_state"] = stateName(injector_->state());
  j["controller"] = sessions_.empty() ? nlohmann::json() : nlohmann::json(sessions_.front().id);
  j["held_buttons"] = buttonNames(held_);
  j["moving"] = active_;
  auto& list = j["sessions"] = nlohmann::json::array();
  for (const Session& s : sessions_) {
    nlohmann::json e;
    e["id"] = s.id;
    e["name"] = s.name;
    e["state"] = &s == &sessions_.front() ? "controlling" : "waiting";
    e["vectors"] = s.vectors;
    e["rejected"] = s.rejected;
    e["last_vector_age_ms"] =
        s.last_vector_us ? nlohmann::json((now_us - s.last_vector_us) / 1000) : nlohmann::json();
    list.push_back(e);
  }
  const Counters& c = counters_;
  j["counters"] = {{"vectors", c.vectors},
                   {"rejected", c.rejected},
                   {"ignored_waiting", c.ignored_waiting},
                   {"injected", c.injected},
                   {"inject_errors", c.inject_errors},
                   {"watchdog_trips", c.watchdog_trips},
                   {"speed_clipped", c.speed_clipped},
                   {"accel_clipped", c.accel_clipped},
                   {"wall_speed_limited", c.wall_speed_limited},
                   {"clicks_refused", c.clicks_refused},
                   {"wheel_steps_refused", c.wheel_steps_refused},
                   {"presses", c.presses},
                   {"releases", c.releases},
                   {"handovers", c.handovers}};
  const LatencySummary l = latency_.summary();
  j["latency_us"] = {{"count", l.count}, {"p50", l.p50_us}, {"p99", l.p99_us}, {"max", l.max_us}};
  return j;
}

std::string MouseService::metricsText() const {
  std::lock_guard lock(mutex_);
  std::ostringstream o;
  const Counters& c = counters_;
  auto counter = [&](const char* name, const char* help, std::uint64_t v) {
    o << "# HELP roomcast_mouse_" << name << " " << help << "\n# TYPE roomcast_mouse_" << name
      << " counter\nroomcast_mouse_" << name << " " << v << "\n";
  };
  counter("vectors_total", "Motion vectors received from registered handhelds.", c.vectors);
  counter("rejected_total", "Motion vectors rejected as invalid (non-finite, absurd).", c.rejected);
  counter("ignored_waiting_total", "Motion vectors from waiting handhelds, ignored.",
          c.ignored_waiting);
  counter("injected_total", "Pointer reports delivered to the injector.", c.injected);
  counter("inject_errors_total", "Pointer reports the injector failed to deliver.",
          c.inject_errors);
  counter("watchdog_trips_total", "Silent controller: pointer stopped and buttons released.",
          c.watchdog_trips);
  counter("speed_clipped_total", "Steps whose speed the safety envelope clipped.", c.speed_clipped);
  counter("accel_clipped_total", "Steps whose acceleration the safety envelope clipped.",
          c.accel_clipped);
  counter("wall_speed_limited_total",
          "Vectors whose motion the bound per editor second (max_speed_px_s) cut.",
          c.wall_speed_limited);
  counter("clicks_refused_total", "Button presses held back by max_clicks_per_s.",
          c.clicks_refused);
  counter("wheel_steps_refused_total", "Wheel steps dropped by max_wheel_steps_per_s.",
          c.wheel_steps_refused);
  o << "# HELP roomcast_mouse_sessions Registered handheld sessions.\n"
       "# TYPE roomcast_mouse_sessions gauge\nroomcast_mouse_sessions "
    << sessions_.size() << "\n";
  o << "# HELP roomcast_mouse_injector_info Pointer injector in use.\n"
       "# TYPE roomcast_mouse_injector_info gauge\nroomcast_mouse_injector_info{injector=\""
    << injector_->name() << "\",state=\"" << stateName(injector_->state()) << "\"} 1\n";
  const LatencySummary l = latency_.summary();
  o << "# HELP roomcast_mouse_latency_us Motion vector received to injected, recent window.\n"
       "# TYPE roomcast_mouse_latency_us summary\n"
    << "roomcast_mouse_latency_us{quantile=\"0.5\"} " << l.p50_us << "\n"
    << "roomcast_mouse_latency_us{quantile=\"0.99\"} " << l.p99_us << "\n"
    << "roomcast_mouse_latency_us_count " << latency_.total() << "\n";
  return o.str();
}

}  // namespace roomcast::input

// roomcast-mouse-check: drives the mouse service with a scripted handheld session against a
// real X display and reads the pointer back (XQueryPointer, and button events on a
// full-screen listener window): the pointer moves by the expected amount, the safety
// envelope clips a spike, clicks and the wheel arrive, and the watchdog releases a held
// button after watchdog_ms of silence. Meant for Xvfb (tests/integration/mouse_xvfb.sh) or
// a spare X session: it moves the pointer and clicks wherever it is. Exit 0 all checks
// pass, 1 a check failed, 2 misuse, 77 no X display / no XTEST (nothing to check).
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/yaml_reader.hpp"
#include "roomcast/input/mouse_service.hpp"

#ifdef ROOMCAST_HAVE_XTEST
#include <X11/Xlib.h>
#endif

using namespace roomcast::input;
using roomcast::monotonicUs;

#ifdef ROOMCAST_HAVE_XTEST
namespace {

// The checker's own view of the display: pointer position, button mask, button events.
class XReader {
 public:
  explicit XReader(const std::string& name)
      : dpy_(XOpenDisplay(name.empty() ? nullptr : name.c_str())) {}
  ~XReader() {
    if (dpy_) XCloseDisplay(dpy_);
  }
  bool ok() const { return dpy_ != nullptr; }
  int width() const { return DisplayWidth(dpy_, DefaultScreen(dpy_)); }
  int height() const { return DisplayHeight(dpy_, DefaultScreen(dpy_)); }

  // A full-screen, undecorated window that receives the clicks.
  void listen() {
    XSetWindowAttributes a{};
    a.override_redirect = True;
    a.event_mask = ButtonPressMask | ButtonReleaseMask | StructureNotifyMask;
    win_ = XCreateWindow(dpy_, DefaultRootWindow(dpy_), 0, 0, width(), height(), 0, CopyFromParent,
                         InputOnly, CopyFromParent, CWOverrideRedirect | CWEventMask, &a);
    XMapRaised(dpy_, win_);
    XEvent e;
    do XNextEvent(dpy_, &e);
    while (e.type != MapNotify);
  }
  void warp(int x, int y) {
    XWarpPointer(dpy_, None, DefaultRootWindow(dpy_), 0, 0, 0, 0, x, y);
    XSync(dpy_, False);
  }
  struct Pointer {
    int x = 0, y = 0;
    unsigned mask = 0;
  };
  Pointer query() {
    Window root, child;
    int rx, ry, wx, wy;
    unsigned mask;
    XSync(dpy_, False);
    XQueryPointer(dpy_, DefaultRootWindow(dpy_), &root, &child, &rx, &ry, &wx, &wy, &mask);
    return {rx, ry, mask};
  }
  // Button events received so far: +button for a press, -button for a release.
  std::vector<int> drainButtons() {
    std::vector<int> out;
    XSync(dpy_, False);
    while (XPending(dpy_)) {
      XEvent e;
      XNextEvent(dpy_, &e);
      if (e.type == ButtonPress) out.push_back(static_cast<int>(e.xbutton.button));
      if (e.type == ButtonRelease) out.push_back(-static_cast<int>(e.xbutton.button));
    }
    return out;
  }

 private:
  Display* dpy_;
  Window win_ = 0;
};

struct Check {
  std::string name;
  bool pass;
  std::string detail;
};

roomcast::v1::MotionVector vector(std::uint64_t seq, float dx, float dy, std::uint32_t buttons,
                                  float wheel = 0) {
  roomcast::v1::MotionVector v;
  v.set_seq(seq);
  v.set_capture_time_us(roomcast::wallTimeUs());
  v.set_dx_px(dx);
  v.set_dy_px(dy);
  v.set_confidence(1.0f);
  v.set_buttons(buttons);
  v.set_wheel(wheel);
  return v;
}

// A scripted handheld: one vector per period, in real time, with the editor's tick.
class Script {
 public:
  Script(MouseService& s, double rate_hz)
      : service_(s), period_us_(static_cast<std::int64_t>(1e6 / rate_hz)) {}
  void send(int n, float dx, float dy, std::uint32_t buttons, float wheel = 0) {
    for (int i = 0; i < n; ++i) {
      sleepUntil(next_);
      const std::int64_t now = monotonicUs();
      service_.onMotion(1, vector(++seq_, dx, dy, buttons, wheel), now);
      service_.tick(now);
      next_ = now + period_us_;
    }
  }
  // Silence: only the editor's 10 ms tick runs, for `ms`.
  void silence(double ms) {
    const std::int64_t end = monotonicUs() + static_cast<std::int64_t>(ms * 1000);
    while (monotonicUs() < end) {
      service_.tick(monotonicUs());
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    next_ = 0;
  }

 private:
  static void sleepUntil(std::int64_t t_us) {
    const std::int64_t d = t_us - monotonicUs();
    if (d > 0) std::this_thread::sleep_for(std::chrono::microseconds(d));
  }
  MouseService& service_;
  std::int64_t period_us_;
  std::int64_t next_ = 0;
  std::uint64_t seq_ = 0;
};

}  // namespace
#endif

int main(int argc, char** argv) {
  CLI::App app{
      "Check the mouse service against a real X display: motion, envelope, clicks, "
      "wheel and watchdog, read back with XQueryPointer"};
  std::string config_path, display, kind = "xtest", log_level = "warn";
  double rate_hz = 100;
  bool json = false;
  app.add_option("--config", config_path,
                 "room file whose mouse section to use (default: built-in defaults)")
      ->check(CLI::ExistingFile);
  app.add_option("--display", display, "X display (default $DISPLAY)");
  app.add_option("--injector", kind,
                 "injector: xtest, uinput or auto (uinput moves the X pointer "
                 "only where the X server reads evdev devices)")
      ->check(CLI::IsMember({"xtest", "uinput", "auto"}));
  app.add_option("--rate-hz", rate_hz, "vectors per second of the scripted handheld")
      ->check(CLI::Range(10.0, 1000.0));
  app.add_flag("--json", json, "print the result as one JSON object");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "roomcast-mouse-check: " << e.what() << " (see --help)\n";
    return 2;
  }
  roomcast::initLogging("roomcast-mouse-check", log_level);

  roomcast::MouseSection mouse;
  if (!config_path.empty()) {
    try {
      mouse = roomcast::loadRoomConfig(config_path).mouse;
    } catch (const roomcast::ConfigError& e) {
      std::cerr << "roomcast-mouse-check: " << e.what() << "\n";
      return 2;
    }
  }

#ifndef ROOMCAST_HAVE_XTEST
  std::cerr << "roomcast-mouse-check: built without libX11/libXtst, nothing to check\n";
  return 77;
#else
  if (display.empty() && std::getenv("DISPLAY")) display = std::getenv("DISPLAY");
  XReader x(display);
  if (!x.ok()) {
    std::cerr << "roomcast-mouse-check: cannot open X display '" << display << "', skipping\n";
    return 77;
  }
  InjectorOptions options;
  options.x_display = display;
  options.x_sync = true;  // the reader's next query must see the injected events
  auto open = [&]() { return makeInjector(kind, options); };
  if (!open()) {
    std::cerr << "roomcast-mouse-check: injector '" << kind << "' not usable, skipping\n";
    return 77;
  }
  x.listen();
  const int cx = x.width() / 2, cy = x.height() / 2;
  std::vector<Check> checks;
  auto record = [&](std::string name, bool pass, std::string detail) {
    checks.push_back({std::move(name), pass, std::move(detail)});
  };

  // 1. Motion: a linear profile with a wide envelope, so the expected amount is exact:
  // every vector moves gain * (dx, dy), inverted as configured.
  const int frames = 60;
  const float mdx = 3, mdy = -2;
  {
    auto p = MouseService::Params::fromConfig(mouse);
    p.filter.accel_exponent = 1.0;
    p.filter.gain = 2.0;
    p.filter.max_speed_px_s = 1e5;
    p.filter.max_accel_px_s2 = 1e8;
    MouseService service(p, open());
    service.registerSession(1, "scripted handheld", rate_hz);
    x.warp(cx, cy);
    Script s(service, rate_hz);
    s.send(frames, mdx, mdy, 0);
    const auto at = x.query();
    const int ex = static_cast<int>(std::lround(frames * mdx * 2.0 * (mouse.invert_x ? -1 : 1)));
    const int ey = static_cast<int>(std::lround(frames * mdy * 2.0 * (mouse.invert_y ? -1 : 1)));
    record("move", at.x - cx == ex && at.y - cy == ey,
           "pointer moved (" + std::to_string(at.x - cx) + ", " + std::to_string(at.y - cy) +
               "), expected (" + std::to_string(ex) + ", " + std::to_string(ey) + ")");
  }

  // 2. Safety envelope with the configured limits: a 400-camera-px spike from rest.
  {
    auto p = MouseService::Params::fromConfig(mouse);
    p.reject_vector_px = std::max(p.reject_vector_px, 1000.0);
    MouseService service(p, open());
    service.registerSession(1, "scripted handheld", rate_hz);
    x.warp(cx, cy);
    Script s(service, rate_hz);
    s.send(1, 400, 0, 0);
    const auto at = x.query();
    const double dt = 1.0 / rate_hz;
    const double bound = std::min(p.filter.max_speed_px_s, p.filter.max_accel_px_s2 * dt) * dt + 1;
    const double moved = std::hypot(at.x - cx, at.y - cy);
    record("envelope", moved > 0 && moved <= bound,
           "a 400 px spike moved the pointer " + std::to_string(moved) + " px (limit " +
               std::to_string(bound) + " px for one frame from rest)");
  }

  // 3-5 share one session, like a user: click, wheel, then a held button and silence.
  auto p = MouseService::Params::fromConfig(mouse);
  MouseService service(p, open());
  service.registerSession(1, "scripted handheld", rate_hz);
  x.warp(cx, cy);
  x.drainButtons();
  Script s(service, rate_hz);
  {
    s.send(3, 0, 0, kButtonLeft);
    const auto held = x.query();
    s.send(3, 0, 0, 0);
    const auto after = x.query();
    s.send(2, 0, 0, kButtonRight);
    const auto right = x.query();
    s.send(2, 0, 0, 0);
    const auto ev = x.drainButtons();
    const std::vector<int> want = {1, -1, 3, -3};
    record("click",
           (held.mask & Button1Mask) && !(after.mask & Button1Mask) && (right.mask & Button3Mask) &&
               ev == want,
           std::string("left held: ") + ((held.mask & Button1Mask) ? "yes" : "no") +
               ", released: " + (!(after.mask & Button1Mask) ? "yes" : "no") +
               ", right held: " + ((right.mask & Button3Mask) ? "yes" : "no") + ", " +
               std::to_string(ev.size()) + " button events on the listener window");
  }
  {
    s.send(4, 0, 0, 0, 0.5f);   // two notches up
    s.send(1, 0, 0, 0, -1.0f);  // one down
    const auto ev = x.drainButtons();
    const std::vector<int> want = {4, -4, 4, -4, 5, -5};
    record("wheel", ev == want, std::to_string(ev.size()) + " wheel button events (want 6)");
  }
  {
    s.send(20, 0, 0, kButtonLeft);  // press and hold, then the handheld goes silent
    const std::int64_t last = monotonicUs();
    const bool held = x.query().mask & Button1Mask;
    s.silence(p.watchdog_ms * 0.8);
    const bool still = x.query().mask & Button1Mask;
    const double still_at_ms = (monotonicUs() - last) / 1e3;
    s.silence(p.watchdog_ms * 0.4);
    const bool released = !(x.query().mask & Button1Mask);
    const auto ev = x.drainButtons();
    const auto c = service.counters();
    record("watchdog",
           held && still && released && c.watchdog_trips == 1 && ev == std::vector<int>{1, -1},
           std::string("held: ") + (held ? "yes" : "no") + ", still held after " +
               std::to_string(static_cast<int>(still_at_ms)) + " ms: " + (still ? "yes" : "no") +
               ", released after " + std::to_string(static_cast<int>(p.watchdog_ms * 1.2)) +
               " ms: " + (released ? "yes" : "no") + ", trips " + std::to_string(c.watchdog_trips));
  }

  const auto lat = service.latency();
  bool all = true;
  for (const auto& c : checks) all = all && c.pass;
  if (json) {
    nlohmann::json j;
    j["injector"] = service.injectorName();
    j["pass"] = all;
    for (const auto& c : checks) j["checks"][c.name] = {{"pass", c.pass}, {"detail", c.detail}};
    j["latency_us"] = {
        {"count", lat.count}, {"p50", lat.p50_us}, {"p99", lat.p99_us}, {"max", lat.max_us}};
    std::cout << j.dump() << "\n";
  } else {
    for (const auto& c : checks)
      std::cout << (c.pass ? "PASS " : "FAIL ") << c.name << ": " << c.detail << "\n";
    std::cout << "injector " << service.injectorName() << ", received->injected (XSync) p50 "
              << lat.p50_us << " us, p99 " << lat.p99_us << " us over " << lat.count
              << " reports\n";
  }
  return all ? 0 : 1;
#endif
}

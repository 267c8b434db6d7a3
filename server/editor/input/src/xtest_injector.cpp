#include "roomcast/input/xtest_injector.hpp"

#include <X11/Xlib.h>
#include <X11/extensions/XTest.h>

#include <cerrno>
#include <cstdlib>

#include <spdlog/spdlog.h>

namespace roomcast::input {

namespace {

// Xlib's default error handler exits the process; a fake event the server refuses must not
// take the editor down with it.
int onXError(Display*, XErrorEvent* event) {
  spdlog::warn(
      "X server refused a request from the pointer injector (error {}, request {}), "
      "continuing",
      static_cast<int>(event->error_code), static_cast<int>(event->request_code));
  return 0;
}

}  // namespace

XTestInjector::XTestInjector(Params params) : params_(std::move(params)) {}

XTestInjector::~XTestInjector() {
  close();
}

int XTestInjector::open() {
  if (state_ == State::Open) return 0;
  close();
  const char* env = std::getenv("DISPLAY");
  display_name_ = !params_.display.empty() ? params_.display : (env ? env : "");
  if (display_name_.empty()) {
    last_error_ = "no X display ($DISPLAY is not set)";
    state_ = State::Failed;
    return -ENODEV;
  }
  display_ = XOpenDisplay(display_name_.c_str());
  if (!display_) {
    last_error_ = "cannot open X display " + display_name_;
    state_ = State::Failed;
    return -ECONNREFUSED;
  }
  int event_base = 0, error_base = 0, major = 0, minor = 0;
  if (!XTestQueryExtension(display_, &event_base, &error_base, &major, &minor)) {
    last_error_ = "X display " + display_name_ + " has no XTEST extension";
    XCloseDisplay(display_);
    display_ = nullptr;
    state_ = State::Failed;
    return -ENOTSUP;
  }
  XSetErrorHandler(onXError);
  // Our fake events must not be held back by another client's grab of the server.
  XTestGrabControl(display_, True);
  state_ = State::Open;
  last_error_.clear();
  return 0;
}

void XTestInjector::close() {
  if (display_) {
    XCloseDisplay(display_);
    display_ = nullptr;
  }
  state_ = State::Closed;
}

int XTestInjector::inject(const PointerReport& report) {
  if (state_ != State::Open) return -ENOTCONN;
  if (report.empty()) return 0;

  if (report.dx_px || report.dy_px)
    XTestFakeRelativeMotionEvent(display_, report.dx_px, report.dy_px, CurrentTime);
  // Core buttons: 1 left, 2 middle, 3 right; 4/5 are wheel up/down.
  static constexpr std::pair<std::uint32_t, unsigned> kButtons[] = {
      {kButtonLeft, 1}, {kButtonMiddle, 2}, {kButtonRight, 3}};
  for (auto [bit, button] : kButtons)
    if (report.press & bit) XTestFakeButtonEvent(display_, button, True, CurrentTime);
  for (auto [bit, button] : kButtons)
    if (report.release & bit) XTestFakeButtonEvent(display_, button, False, CurrentTime);
  const unsigned wheel_button = report.wheel_steps > 0 ? 4 : 5;
  for (int i = 0; i < std::abs(report.wheel_steps); ++i) {
    XTestFakeButtonEvent(display_, wheel_button, True, CurrentTime);
    XTestFakeButtonEvent(display_, wheel_button, False, CurrentTime);
  }
  if (params_.sync)
    XSync(display_, False);
  else
    XFlush(display_);
  return 0;
}

std::string XTestInjector::describe() const {
  if (state_ == State::Open) return "xtest on X display " + display_name_;
  return last_error_.empty() ? "xtest (closed)" : last_error_;
}

}  // namespace roomcast::input

#pragma once
// XTestInjector: moves the X11 pointer with the XTEST extension (XTestFakeRelativeMotionEvent,
// XTestFakeButtonEvent, wheel as buttons 4/5) on its own Display connection. The fallback
// when /dev/uinput is not usable; X11 only (not Wayland). open() connects to the display
// ($DISPLAY unless one is given) and checks the extension; close() disconnects. Xlib is not
// initialised for threads: one thread at a time calls an injector. Only built when libX11
// and libXtst were found (haveXTest()).
#include <string>

#include "roomcast/input/pointer_injector.hpp"

struct _XDisplay;

namespace roomcast::input {

class XTestInjector final : public PointerInjector {
 public:
  struct Params {
    std::string display;  // empty: $DISPLAY
    bool sync = false;    // XSync after each report (waits until the server processed it)
  };

  explicit XTestInjector(Params params);
  ~XTestInjector() override;

  std::string name() const override { return "xtest"; }
  int open() override;
  void close() override;
  State state() const override { return state_; }
  int inject(const PointerReport& report) override;
  std::string describe() const override;

 private:
  Params params_;
  _XDisplay* display_ = nullptr;
  State state_ = State::Closed;
  std::string display_name_;
  std::string last_error_;
};

}  // namespace roomcast::input

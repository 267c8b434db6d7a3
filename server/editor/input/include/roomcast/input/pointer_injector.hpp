#pragma once
// PointerInjector: the operating system's pointer as seen by the mouse service. One report
// moves the pointer by whole screen pixels, presses/releases buttons and turns the wheel;
// a report is delivered as one atomic step (one SYN_REPORT with uinput, one XFlush with
// XTest). Lifecycle (libcamera habit): the constructor only stores its configuration,
// open() talks to the device and returns 0 or -errno, close() is safe to call twice and the
// destructor calls it; copying is disabled. An injector is not thread-safe: one thread (the
// editor's io thread, through MouseService) calls it.
#include <cerrno>
#include <cstdint>
#include <memory>
#include <string>

namespace roomcast::input {

// Button bits, the same as roomcast.v1.MotionVector.buttons.
enum Button : std::uint32_t {
  kButtonLeft = 1u << 0,
  kButtonRight = 1u << 1,
  kButtonMiddle = 1u << 2,
};
inline constexpr std::uint32_t kAllButtons = kButtonLeft | kButtonRight | kButtonMiddle;

struct PointerReport {
  int dx_px = 0;              // screen pixels, +x right
  int dy_px = 0;              // +y down
  int wheel_steps = 0;        // +1 = one notch away from the user (scroll up)
  std::uint32_t press = 0;    // Button bits pressed in this report (after the motion)
  std::uint32_t release = 0;  // Button bits released in this report (after the motion)

  bool empty() const { return dx_px == 0 && dy_px == 0 && wheel_steps == 0 && !press && !release; }
};

class PointerInjector {
 public:
  enum class State { Closed, Open, Failed };

  PointerInjector() = default;
  PointerInjector(const PointerInjector&) = delete;
  PointerInjector& operator=(const PointerInjector&) = delete;
  virtual ~PointerInjector() = default;

  // "uinput", "xtest" or "none": what /api/state and HandheldStatus.injector show.
  virtual std::string name() const = 0;
  // Opens the device; 0 or -errno. Safe to call on an open injector (returns 0).
  virtual int open() = 0;
  virtual void close() = 0;
  virtual State state() const = 0;
  // Delivers one report; 0 or -errno. An error moves the injector to State::Failed.
  virtual int inject(const PointerReport& report) = 0;
  // Human-readable detail of the open device or of the last failure (for logs/dashboard).
  virtual std::string describe() const { return name(); }

  int move(int dx_px, int dy_px) { return inject({dx_px, dy_px, 0, 0, 0}); }
  int buttonDown(std::uint32_t buttons) { return inject({0, 0, 0, buttons, 0}); }
  int buttonUp(std::uint32_t buttons) { return inject({0, 0, 0, 0, buttons}); }
  int wheel(int steps) { return inject({0, 0, steps, 0, 0}); }
};

// Discards every report ("none"): the editor still runs, counts and shows the vectors.
class NullInjector final : public PointerInjector {
 public:
  std::string name() const override { return "none"; }
  int open() override {
    state_ = State::Open;
    return 0;
  }
  void close() override { state_ = State::Closed; }
  State state() const override { return state_; }
  int inject(const PointerReport&) override { return state_ == State::Open ? 0 : -ENOTCONN; }

 private:
  State state_ = State::Closed;
};

struct InjectorOptions {
  std::string uinput_path = "/dev/uinput";
  std::string x_display;  // empty: $DISPLAY
  bool x_sync = false;    // XTest: XSync (wait for the server) instead of XFlush
};

// Creates and opens an injector. kind "auto": uinput when /dev/uinput opens, else XTest when
// the X display opens and has the XTEST extension, else "none"; never returns null. An
// explicit "uinput"/"xtest" that cannot be opened, or an unknown kind, returns null. Every
// choice and every failure is logged with its reason.
std::unique_ptr<PointerInjector> makeInjector(const std::string& kind,
                                              const InjectorOptions& options = {});

// True when this build has the XTest injector (libX11 + libXtst were found).
bool haveXTest();

}  // namespace roomcast::input

#pragma once
// UinputInjector: a virtual mouse created through Linux /dev/uinput. It works under X11,
// Wayland and the console alike, because the kernel presents it as an ordinary input
// device (libinput then treats it like any USB mouse, including the desktop's own pointer
// acceleration). open() creates the device (REL_X, REL_Y, REL_WHEEL, BTN_LEFT/RIGHT/MIDDLE),
// close() destroys it. All system calls go through UinputSystem, so the event stream is
// unit-tested with a fake; LinuxUinputSystem is the real one. Thread: one caller at a time.
#include <cstdint>
#include <string>

#include "roomcast/input/pointer_injector.hpp"

namespace roomcast::input {

// The seam over the three system calls the injector uses. Each returns the system call's
// result, or -errno on failure; none of them logs.
class UinputSystem {
 public:
  virtual ~UinputSystem() = default;
  virtual int open(const std::string& path, int flags) = 0;                 // fd or -errno
  virtual int ioctl(int fd, unsigned long request, unsigned long arg) = 0;  // >= 0 or -errno
  virtual long write(int fd, const void* data, std::size_t bytes) = 0;      // bytes or -errno
  virtual int close(int fd) = 0;
};

class LinuxUinputSystem final : public UinputSystem {
 public:
  int open(const std::string& path, int flags) override;
  int ioctl(int fd, unsigned long request, unsigned long arg) override;
  long write(int fd, const void* data, std::size_t bytes) override;
  int close(int fd) override;
};

// The process-wide real system (stateless).
UinputSystem& linuxUinputSystem();

class UinputInjector final : public PointerInjector {
 public:
  struct Params {
    std::string path = "/dev/uinput";
    std::string device_name = "roomcast virtual pointer";
    std::uint16_t vendor = 0x1209;   // pid.codes open-source vendor id
    std::uint16_t product = 0x7263;  // "rc"
  };

  // `system` is borrowed and must outlive the injector.
  explicit UinputInjector(Params params, UinputSystem& system = linuxUinputSystem());
  ~UinputInjector() override;

  std::string name() const override { return "uinput"; }
  int open() override;
  void close() override;
  State state() const override { return state_; }
  int inject(const PointerReport& report) override;
  std::string describe() const override;

  // The kernel's name for the created device ("input23"), empty when unknown.
  const std::string& sysName() const { return sys_name_; }

 private:
  int setup();

  Params params_;
  UinputSystem& sys_;
  int fd_ = -1;
  State state_ = State::Closed;
  std::string sys_name_;
  std::string last_error_;
};

}  // namespace roomcast::input

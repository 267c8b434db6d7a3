#include "roomcast/input/uinput_injector.hpp"

#include <fcntl.h>
#include <linux/uinput.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace roomcast::input {

int LinuxUinputSystem::open(const std::string& path, int flags) {
  int fd = ::open(path.c_str(), flags);
  return fd < 0 ? -errno : fd;
}

int LinuxUinputSystem::ioctl(int fd, unsigned long request, unsigned long arg) {
  int ret = ::ioctl(fd, request, arg);
  return ret < 0 ? -errno : ret;
}

long LinuxUinputSystem::write(int fd, const void* data, std::size_t bytes) {
  ssize_t n;
  do {
    n = ::write(fd, data, bytes);
  } while (n < 0 && errno == EINTR);
  return n < 0 ? -errno : static_cast<long>(n);
}

int LinuxUinputSystem::close(int fd) {
  return ::close(fd) < 0 ? -errno : 0;
}

UinputSystem& linuxUinputSystem() {
  static LinuxUinputSystem system;
  return system;
}

UinputInjector::UinputInjector(Params params, UinputSystem& system)
    : params_(std::move(params)), sys_(system) {}

UinputInjector::~UinputInjector() {
  close();
}

int UinputInjector::open() {
  if (state_ == State::Open) return 0;
  if (fd_ >= 0) close();
  int fd = sys_.open(params_.path, O_WRONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    last_error_ = "cannot open " + params_.path + ": " + std::strerror(-fd);
    state_ = State::Failed;
    return fd;
  }
  fd_ = fd;
  int ret = setup();
  if (ret < 0) {
    sys_.close(fd_);
    fd_ = -1;
    state_ = State::Failed;
    return ret;
  }
  state_ = State::Open;
  last_error_.clear();
  return 0;
}

int UinputInjector::setup() {
  struct Bit {
    unsigned long request;
    int value;
    const char* what;
  };
  const Bit bits[] = {
      {UI_SET_EVBIT, EV_KEY, "EV_KEY"},        {UI_SET_EVBIT, EV_REL, "EV_REL"},
      {UI_SET_EVBIT, EV_SYN, "EV_SYN"},        {UI_SET_KEYBIT, BTN_LEFT, "BTN_LEFT"},
      {UI_SET_KEYBIT, BTN_RIGHT, "BTN_RIGHT"}, {UI_SET_KEYBIT, BTN_MIDDLE, "BTN_MIDDLE"},
      {UI_SET_RELBIT, REL_X, "REL_X"},         {UI_SET_RELBIT, REL_Y, "REL_Y"},
      {UI_SET_RELBIT, REL_WHEEL, "REL_WHEEL"}, {UI_SET_PROPBIT, INPUT_PROP_POINTER, "POINTER"},
  };
  for (const Bit& b : bits) {
    int ret = sys_.ioctl(fd_, b.request, static_cast<unsigned long>(b.value));
    if (ret < 0) {
      last_error_ = std::string("cannot enable ") + b.what + " on " + params_.path + ": " +
                    std::strerror(-ret);
      return ret;
    }
  }

  uinput_setup setup{};
  setup.id.bustype = BUS_VIRTUAL;
  setup.id.vendor = params_.vendor;
  setup.id.product = params_.product;
  setup.id.version = 1;
  std::strncpy(setup.name, params_.device_name.c_str(), UINPUT_MAX_NAME_SIZE - 1);
  int ret = sys_.ioctl(fd_, UI_DEV_SETUP, reinterpret_cast<unsigned long>(&setup));
  if (ret < 0) {
    // UI_DEV_SETUP appeared in Linux 4.5; older kernels are not supported.
    last_error_ = "UI_DEV_SETUP failed on " + params_.path + ": " + std::strerror(-ret);
    return ret;
  }
  ret = sys_.ioctl(fd_, UI_DEV_CREATE, 0);
  if (ret < 0) {
    last_error_ = "UI_DEV_CREATE failed on " + params_.path + ": " + std::strerror(-ret);
    return ret;
  }

  // The sysfs name is only for the log and the device test; a failure here is harmless.
  std::array<char, 64> sys_name{};
  ret = sys_.ioctl(fd_, UI_GET_SYSNAME(sys_name.size()),
                   reinterpret_cast<unsigned long>(sys_name.data()));
  sys_name_ = ret >= 0 ? std::string(sys_name.data(), strnlen(sys_name.data(), sys_name.size()))
                       : std::string();
  return 0;
}

void UinputInjector::close() {
  if (fd_ >= 0) {
    sys_.ioctl(fd_, UI_DEV_DESTROY, 0);
    sys_.close(fd_);
    fd_ = -1;
  }
  state_ = State::Closed;
}

int UinputInjector::inject(const PointerReport& report) {
  if (state_ != State::Open) return -ENOTCONN;
  if (report.empty()) return 0;

  // At most 2 motion + 1 wheel + 3 press + 3 release + SYN.
  std::array<input_event, 10> events{};
  std::size_t n = 0;
  auto add = [&](unsigned short type, unsigned short code, int value) {
    input_event& e = events[n++];
    e.type = type;
    e.code = code;
    e.value = value;
  };
  if (report.dx_px) add(EV_REL, REL_X, report.dx_px);
  if (report.dy_px) add(EV_REL, REL_Y, report.dy_px);
  if (report.wheel_steps) add(EV_REL, REL_WHEEL, report.wheel_steps);
  static constexpr std::pair<std::uint32_t, unsigned short> kKeys[] = {
      {kButtonLeft, BTN_LEFT}, {kButtonRight, BTN_RIGHT}, {kButtonMiddle, BTN_MIDDLE}};
  for (auto [bit, code] : kKeys)
    if (report.press & bit) add(EV_KEY, code, 1);
  for (auto [bit, code] : kKeys)
    if (report.release & bit) add(EV_KEY, code, 0);
  add(EV_SYN, SYN_REPORT, 0);

  // The kernel stamps the events itself; time fields stay zero.
  const std::size_t bytes = n * sizeof(input_event);
  long written = sys_.write(fd_, events.data(), bytes);
  if (written < 0 || static_cast<std::size_t>(written) != bytes) {
    int err = written < 0 ? static_cast<int>(written) : -EIO;
    last_error_ = "write to " + params_.path + " failed: " + std::strerror(-err);
    state_ = State::Failed;
    return err;
  }
  return 0;
}

std::string UinputInjector::describe() const {
  if (state_ == State::Open)
    return "uinput " + params_.path + " '" + params_.device_name + "'" +
           (sys_name_.empty() ? "" : " (" + sys_name_ + ")");
  return last_error_.empty() ? "uinput (closed)" : last_error_;
}

}  // namespace roomcast::input

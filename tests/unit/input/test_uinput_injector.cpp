#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <linux/uinput.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <vector>

#include "roomcast/input/uinput_injector.hpp"

using namespace roomcast::input;

namespace {

struct Ev {
  int type, code, value;
  bool operator==(const Ev&) const = default;
};
std::ostream& operator<<(std::ostream& o, const Ev& e) {
  return o << "{" << e.type << "," << e.code << "," << e.value << "}";
}

// Records what the injector asks of the kernel.
class FakeUinput : public UinputSystem {
 public:
  int open(const std::string& path, int) override {
    opened_path = path;
    if (open_error) return -open_error;
    open_fds++;
    return 42;
  }
  int ioctl(int fd, unsigned long request, unsigned long arg) override {
    EXPECT_EQ(fd, 42);
    if (request == fail_request) return -EINVAL;
    if (request == UI_DEV_SETUP) {
      setup = *reinterpret_cast<const uinput_setup*>(arg);
    } else if (request == UI_SET_EVBIT || request == UI_SET_KEYBIT || request == UI_SET_RELBIT ||
               request == UI_SET_PROPBIT) {
      bits[request].push_back(static_cast<int>(arg));
    } else if (request == UI_DEV_CREATE) {
      created++;
    } else if (request == UI_DEV_DESTROY) {
      destroyed++;
    } else if (request == UI_GET_SYSNAME(64)) {
      std::strcpy(reinterpret_cast<char*>(arg), "input7");
    } else {
      ADD_FAILURE() << "unexpected ioctl " << request;
    }
    return 0;
  }
  long write(int fd, const void* data, std::size_t bytes) override {
    EXPECT_EQ(fd, 42);
    EXPECT_EQ(bytes % sizeof(input_event), 0u);
    if (write_error) return -write_error;
    const auto* e = static_cast<const input_event*>(data);
    std::vector<Ev> report;
    for (std::size_t i = 0; i < bytes / sizeof(input_event); ++i)
      report.push_back({e[i].type, e[i].code, e[i].value});
    writes.push_back(report);
    return static_cast<long>(bytes);
  }
  int close(int fd) override {
    EXPECT_EQ(fd, 42);
    open_fds--;
    return 0;
  }

  int open_error = 0, write_error = 0;
  unsigned long fail_request = 0;
  std::string opened_path;
  std::map<unsigned long, std::vector<int>> bits;
  uinput_setup setup{};
  int created = 0, destroyed = 0, open_fds = 0;
  std::vector<std::vector<Ev>> writes;
};

UinputInjector::Params params() {
  UinputInjector::Params p;
  p.path = "/dev/fake-uinput";
  return p;
}

}  // namespace

TEST(UinputInjector, OpenCreatesARelativeMouse) {
  FakeUinput sys;
  UinputInjector inj(params(), sys);
  EXPECT_EQ(inj.state(), PointerInjector::State::Closed);
  ASSERT_EQ(inj.open(), 0);
  EXPECT_EQ(inj.state(), PointerInjector::State::Open);
  EXPECT_EQ(sys.opened_path, "/dev/fake-uinput");
  EXPECT_THAT(sys.bits[UI_SET_EVBIT], testing::IsSupersetOf({EV_KEY, EV_REL}));
  EXPECT_THAT(sys.bits[UI_SET_KEYBIT],
              testing::UnorderedElementsAre(BTN_LEFT, BTN_RIGHT, BTN_MIDDLE));
  EXPECT_THAT(sys.bits[UI_SET_RELBIT], testing::UnorderedElementsAre(REL_X, REL_Y, REL_WHEEL));
  EXPECT_STREQ(sys.setup.name, "roomcast virtual pointer");
  EXPECT_EQ(sys.setup.id.bustype, BUS_VIRTUAL);
  EXPECT_EQ(sys.created, 1);
  EXPECT_EQ(inj.sysName(), "input7");
  EXPECT_EQ(inj.name(), "uinput");
  EXPECT_EQ(inj.open(), 0);  // already open: no second device
  EXPECT_EQ(sys.created, 1);
}

TEST(UinputInjector, MissingDeviceIsAnErrorState) {
  FakeUinput sys;
  sys.open_error = ENOENT;
  UinputInjector inj(params(), sys);
  EXPECT_EQ(inj.open(), -ENOENT);
  EXPECT_EQ(inj.state(), PointerInjector::State::Failed);
  EXPECT_THAT(inj.describe(), testing::HasSubstr("/dev/fake-uinput"));
  EXPECT_THAT(inj.describe(), testing::HasSubstr("No such file"));
  EXPECT_EQ(inj.move(1, 1), -ENOTCONN);
}

TEST(UinputInjector, FailedCreateClosesTheFd) {
  FakeUinput sys;
  sys.fail_request = UI_DEV_CREATE;
  UinputInjector inj(params(), sys);
  EXPECT_EQ(inj.open(), -EINVAL);
  EXPECT_EQ(sys.open_fds, 0);
  EXPECT_THAT(inj.describe(), testing::HasSubstr("UI_DEV_CREATE"));
}

TEST(UinputInjector, ReportsAreRelativeEventsEndedBySyn) {
  FakeUinput sys;
  UinputInjector inj(params(), sys);
  ASSERT_EQ(inj.open(), 0);
  ASSERT_EQ(inj.move(5, -3), 0);
  ASSERT_EQ(inj.buttonDown(kButtonLeft | kButtonMiddle), 0);
  ASSERT_EQ(inj.buttonUp(kButtonLeft), 0);
  ASSERT_EQ(inj.wheel(-2), 0);
  ASSERT_EQ(inj.inject({0, 4, 0, kButtonRight, kButtonMiddle}), 0);
  EXPECT_EQ(inj.inject({}), 0);  // nothing to say: nothing written
  const std::vector<std::vector<Ev>> want = {
      {{EV_REL, REL_X, 5}, {EV_REL, REL_Y, -3}, {EV_SYN, SYN_REPORT, 0}},
      {{EV_KEY, BTN_LEFT, 1}, {EV_KEY, BTN_MIDDLE, 1}, {EV_SYN, SYN_REPORT, 0}},
      {{EV_KEY, BTN_LEFT, 0}, {EV_SYN, SYN_REPORT, 0}},
      {{EV_REL, REL_WHEEL, -2}, {EV_SYN, SYN_REPORT, 0}},
      {{EV_REL, REL_Y, 4},
       {EV_KEY, BTN_RIGHT, 1},
       {EV_KEY, BTN_MIDDLE, 0},
       {EV_SYN, SYN_REPORT, 0}},
  };
  EXPECT_EQ(sys.writes, want);
}

TEST(UinputInjector, WriteErrorMovesToFailed) {
  FakeUinput sys;
  UinputInjector inj(params(), sys);
  ASSERT_EQ(inj.open(), 0);
  sys.write_error = ENODEV;
  EXPECT_EQ(inj.move(1, 0), -ENODEV);
  EXPECT_EQ(inj.state(), PointerInjector::State::Failed);
  EXPECT_THAT(inj.describe(), testing::HasSubstr("write"));
  sys.write_error = 0;
  ASSERT_EQ(inj.open(), 0);  // reopen recreates the device
  EXPECT_EQ(sys.created, 2);
  EXPECT_EQ(sys.destroyed, 1);
  EXPECT_EQ(inj.move(1, 0), 0);
}

TEST(UinputInjector, CloseIsIdempotentAndDestructorCloses) {
  FakeUinput sys;
  {
    UinputInjector inj(params(), sys);
    ASSERT_EQ(inj.open(), 0);
    inj.close();
    inj.close();
    EXPECT_EQ(sys.destroyed, 1);
    EXPECT_EQ(sys.open_fds, 0);
    ASSERT_EQ(inj.open(), 0);
  }
  EXPECT_EQ(sys.destroyed, 2);
  EXPECT_EQ(sys.open_fds, 0);
}

TEST(MakeInjector, ExplicitKindThatCannotOpenIsNull) {
  InjectorOptions o;
  o.uinput_path = "/nonexistent/uinput";
  o.x_display = ":9876";  // no such display
  EXPECT_EQ(makeInjector("uinput", o), nullptr);
  EXPECT_EQ(makeInjector("xtest", o), nullptr);
  EXPECT_EQ(makeInjector("joystick", o), nullptr);
}

TEST(MakeInjector, AutoFallsBackToNone) {
  InjectorOptions o;
  o.uinput_path = "/nonexistent/uinput";
  o.x_display = ":9876";
  auto inj = makeInjector("auto", o);
  ASSERT_NE(inj, nullptr);
  EXPECT_EQ(inj->name(), "none");
  EXPECT_EQ(inj->state(), PointerInjector::State::Open);
  EXPECT_EQ(inj->move(3, 3), 0);
  auto none = makeInjector("none", o);
  ASSERT_NE(none, nullptr);
  EXPECT_EQ(none->name(), "none");
}

// The uinput injector against the real kernel: creates the virtual mouse, finds its evdev
// node through sysfs and reads back the events a user's desktop would see. Needs write
// access to /dev/uinput and read access to /dev/input/event*; exits 77 (skipped) otherwise.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/input.h>
#include <poll.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <vector>

#include "roomcast/input/uinput_injector.hpp"

using namespace roomcast::input;

namespace {

bool uinputUsable() {
  int fd = ::open("/dev/uinput", O_WRONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

std::string eventNode(const std::string& sys_name) {
  const std::filesystem::path dir = "/sys/devices/virtual/input/" + sys_name;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind("event", 0) == 0)
      return "/dev/input/" + e.path().filename().string();
  return {};
}

struct Read {
  int type, code, value;
};

std::vector<Read> readEvents(int fd, std::size_t want) {
  std::vector<Read> out;
  while (out.size() < want) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 2000) <= 0) break;
    input_event e{};
    if (::read(fd, &e, sizeof e) != static_cast<ssize_t>(sizeof e)) break;
    out.push_back({e.type, e.code, e.value});
  }
  return out;
}

}  // namespace

TEST(UinputDevice, EventsReachTheKernelDevice) {
  UinputInjector inj(UinputInjector::Params{});
  ASSERT_EQ(inj.open(), 0) << inj.describe();
  ASSERT_FALSE(inj.sysName().empty());
  std::string node;
  for (int i = 0; i < 50 && node.empty(); ++i) {  // udev creates the node asynchronously
    node = eventNode(inj.sysName());
    if (node.empty()) ::usleep(20'000);
  }
  ASSERT_FALSE(node.empty()) << "no event node for " << inj.sysName();
  int fd = -1;
  for (int i = 0; i < 50 && fd < 0; ++i) {
    fd = ::open(node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) ::usleep(20'000);
  }
  if (fd < 0) GTEST_SKIP() << "cannot read " << node;
  ASSERT_EQ(inj.inject({7, -4, 0, kButtonLeft, 0}), 0);
  ASSERT_EQ(inj.buttonUp(kButtonLeft), 0);
  auto ev = readEvents(fd, 6);
  ::close(fd);
  ASSERT_EQ(ev.size(), 6u);
  EXPECT_EQ(ev[0].type, EV_REL);
  EXPECT_EQ(ev[0].code, REL_X);
  EXPECT_EQ(ev[0].value, 7);
  EXPECT_EQ(ev[1].code, REL_Y);
  EXPECT_EQ(ev[1].value, -4);
  EXPECT_EQ(ev[2].code, BTN_LEFT);
  EXPECT_EQ(ev[2].value, 1);
  EXPECT_EQ(ev[3].type, EV_SYN);
  EXPECT_EQ(ev[4].code, BTN_LEFT);
  EXPECT_EQ(ev[4].value, 0);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  // Listing the tests (CTest's discovery, --gtest_list_tests) needs no device.
  if (!testing::GTEST_FLAG(list_tests) && !uinputUsable()) {
    std::printf("SKIP: /dev/uinput is missing or not writable here\n");
    return 77;
  }
  return RUN_ALL_TESTS();
}

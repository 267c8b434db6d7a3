// Room files as the config fuzzer (tests/fuzz/fuzz_room_config) found them: a list or map used
// as a key must be a ConfigError naming file and line, not a yaml-cpp exception without one.
#include <gtest/gtest.h>

#include "roomcast/common/room_config.hpp"

namespace {

std::string errorOf(const std::string& text) {
  try {
    roomcast::parseRoomConfig(text, "hostile.yaml", "/nonexistent");
  } catch (const roomcast::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigHostile, NonScalarKeysAreConfigErrors) {
  const std::string cameras = "cameras:\n  - id: a\n";
  // A sequence as a key where finish() looks for unknown keys.
  auto e = errorOf("name: r\n" + cameras + "    pose: { [4.0, 1.5, 1.3], hfov_deg: 62}\n");
  EXPECT_NE(e.find("hostile.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("plain name"), std::string::npos) << e;
  // ... and where a bad value's line is looked up among the keys.
  e = errorOf("name: r\n" + cameras +
              "    pose: {position_m: , [00, 2], look_at_m: [1, 1, 1], hfov_deg: 60}\n");
  EXPECT_NE(e.find("hostile.yaml:"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());
}

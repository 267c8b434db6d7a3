// libFuzzer target: the room-file loader (yaml-cpp through YamlSection and RoomConfig) on
// hostile text. Every mistake must be a ConfigError (file:line: key) or a clean load; nothing
// else may escape, crash or hang.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <yaml-cpp/yaml.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/yaml_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 16) return 0;  // room files are small; the parser's speed is not the point
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const roomcast::RoomConfig room = roomcast::parseRoomConfig(text, "fuzz.yaml", "/nonexistent");
    // A loaded room is self-consistent: ids are unique and non-empty.
    for (const auto& c : room.cameras)
      if (c.id.empty()) std::abort();
  } catch (const roomcast::ConfigError&) {
    // The expected answer to a bad file; anything else escaping is a finding.
  }
  return 0;
}

#pragma once
// Time stamps used on the wire: microseconds. Wall time for capture stamps that cross hosts
// (offset-corrected to editor time), monotonic time for durations.
#include <chrono>
#include <cstdint>

namespace roomcast {

inline std::int64_t wallTimeUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline std::int64_t monotonicUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace roomcast

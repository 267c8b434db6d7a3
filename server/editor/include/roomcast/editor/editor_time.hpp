#pragma once
// EditorTime: the editor's two clocks at one moment, read once by whoever drives the
// EditorCore and passed in, so that the protocol logic reads no clock of its own and tests
// drive it exactly.
// - wall_us is editor time: the wall clock (system_clock) that workers correct their capture
//   stamps to. Whatever is compared with a capture time or with another host's stamp runs on
//   it: camera health, the reports of one moment, the director and its cuts, the programme
//   and its latency, head-pose ages, ClockPong, /api/state's time_us, the date of a pairing.
// - mono_us is the monotonic clock (steady_clock), for intervals measured on this host only:
//   handshake timeouts, flood budgets, pairing codes and their pause, the devices-file
//   check, the pointer (MouseService), the ingress rate and the rho history's sampling.

#include <cstdint>
#include <functional>

#include "roomcast/common/clock.hpp"

namespace roomcast::editor {

struct EditorTime {
  std::int64_t wall_us = 0;
  std::int64_t mono_us = 0;

  // Both clocks now, for the programs that drive the core (Server, EditorApp).
  static EditorTime now() { return {wallTimeUs(), monotonicUs()}; }
};

// Where a program's EditorTime comes from: EditorTime::now when empty. An evaluation may drive
// the editor on a clock of its own (roomcast-eval room: the videos' frame times).
using EditorClock = std::function<EditorTime()>;

}  // namespace roomcast::editor

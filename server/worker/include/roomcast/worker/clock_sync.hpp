#pragma once
// NTP-style estimate of the offset between the worker's wall clock and the editor's, from
// ClockPing/ClockPong rounds (proto/roomcast.proto, "Clocks"): for a round with t0 = ping
// sent, t1 = editor received, t2 = editor replied, t3 = pong received, offset =
// ((t1 - t0) + (t2 - t3)) / 2 and round-trip time = (t3 - t0) - (t2 - t1). The round with
// the smallest round-trip time among the last `window` rounds wins: a round delayed on one
// leg by a busy network skews the offset by up to half its extra delay, and the fastest
// round is the least skewed. A round that no longer fits the window's offset (a clock stepped
// on either host) restarts the window, so a step is followed at the next round. Pure computation;
// one thread (the network thread) feeds it, the owner guards it when others read.

#include <cstddef>
#include <cstdint>
#include <deque>

namespace roomcast::worker {

class ClockSync {
 public:
  struct Params {
    std::size_t window = 8;               // recent rounds considered
    std::int64_t max_rtt_us = 2'000'000;  // rounds slower than this are ignored
    // A round whose offset is further than this beyond what both round trips allow from the
    // best round's is a clock step: the window restarts from it.
    std::int64_t step_tolerance_us = 5'000;
  };
  struct Round {
    std::int64_t offset_us = 0;  // editor - local
    std::int64_t rtt_us = 0;
  };

  ClockSync() = default;
  explicit ClockSync(Params params) : params_(params) {}

  // Adds one round. Returns false (and ignores it) when the stamps are inconsistent
  // (negative round trip or reply before receipt) or the round took longer than max_rtt_us.
  bool addRound(std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3);
  void reset() { rounds_.clear(); }

  bool hasEstimate() const { return !rounds_.empty(); }
  // The chosen round (smallest RTT in the window); zeros without an estimate.
  Round best() const;
  std::int64_t offsetUs() const { return best().offset_us; }
  std::int64_t toEditorTime(std::int64_t local_us) const { return local_us + offsetUs(); }
  std::size_t rounds() const { return rounds_.size(); }
  // Clock steps seen (rounds that restarted the window).
  std::uint64_t steps() const { return steps_; }

 private:
  Params params_;
  std::deque<Round> rounds_;
  std::uint64_t steps_ = 0;
};

}  // namespace roomcast::worker

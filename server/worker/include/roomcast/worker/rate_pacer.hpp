#pragma once
// Thins a stream of frames to an asked rate: the worker's one pacer for thumbnails, head
// crops and full frames. Frames are due one period apart on a schedule of its own, not
// counted from the last kept frame's capture time, so a camera at the asked rate whose
// frames jitter by a few ms keeps every frame, a faster camera is thinned to the asked rate
// on average (30 fps asked 4 per s: 4 per s, where "a period after the last one" gives 3.75),
// and after a gap (a pause, a lost session, a slower camera) the schedule restarts at the next
// frame instead of letting frames through back to back to catch up. Plain data; one owner
// thread.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace roomcast::worker {

class RatePacer {
 public:
  // Whether the frame captured at `t_us` (monotonic) is due at `fps` per second; fps <= 0 (or
  // NaN) is no limit: every frame is due. The rate may change between calls.
  bool due(std::int64_t t_us, double fps) {
    if (!(fps > 0) || !std::isfinite(fps)) return true;
    const auto period = std::max<std::int64_t>(1, static_cast<std::int64_t>(1e6 / fps));
    if (t_us < next_due_us_ - period / 4) return false;  // over the rate: skip
    // On schedule (early by up to a quarter period, or late by less than one): the next is
    // a period after this one was due; later than that (a gap): a period after this frame.
    next_due_us_ = t_us - next_due_us_ >= period ? t_us + period : next_due_us_ + period;
    return true;
  }

 private:
  std::int64_t next_due_us_ = 0;
};

}  // namespace roomcast::worker

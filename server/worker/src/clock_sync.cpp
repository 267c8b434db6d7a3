#include "roomcast/worker/clock_sync.hpp"

namespace roomcast::worker {

bool ClockSync::addRound(std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3) {
  if (t3 < t0 || t2 < t1) return false;
  const std::int64_t rtt = (t3 - t0) - (t2 - t1);
  if (rtt < 0 || rtt > params_.max_rtt_us) return false;
  // Halve each difference before adding: wall-clock stamps near 2^51 us cannot overflow.
  const std::int64_t offset = (t1 - t0) / 2 + (t2 - t3) / 2;
  // Each round puts the true offset within +-rtt/2 of its own. A round whose interval does
  // not meet the best one's (beyond step_tolerance_us) saw another offset: a clock stepped
  // (NTP on either host), so the older rounds describe a clock that is gone.
  if (!rounds_.empty()) {
    const Round b = best();
    const std::int64_t gap = offset > b.offset_us ? offset - b.offset_us : b.offset_us - offset;
    if (gap > (rtt + b.rtt_us) / 2 + params_.step_tolerance_us) {
      rounds_.clear();
      ++steps_;
    }
  }
  rounds_.push_back({offset, rtt});
  while (rounds_.size() > params_.window) rounds_.pop_front();
  return true;
}

ClockSync::Round ClockSync::best() const {
  Round best;
  bool first = true;
  for (const auto& r : rounds_) {
    if (first || r.rtt_us < best.rtt_us) best = r;
    first = false;
  }
  return best;
}

}  // namespace roomcast::worker

#include "roomcast/editor/pairing_code.hpp"

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"

namespace roomcast::editor {

namespace {
constexpr std::int64_t kForgetUs = 86'400'000'000;  // a day after a source's lockout ended
}

PairingCode::Params PairingCode::Params::fromConfig(const EditorSection& editor) {
  Params p;
  p.code_s = editor.pairing_code_s;
  p.max_failures = editor.pairing_max_failures;
  p.lockout_s = editor.pairing_lockout_s;
  return p;
}

std::string PairingCode::open(std::int64_t now_us) {
  code_ = randomDigits(6);
  expires_us_ = now_us + static_cast<std::int64_t>(params_.code_s * 1e6);
  window_failures_ = 0;
  forgetOldSources(now_us);
  return code_;
}

double PairingCode::expiresInS(std::int64_t now_us) const {
  if (!isOpen(now_us)) return 0.0;
  return static_cast<double>(expires_us_ - now_us) * 1e-6;
}

int PairingCode::lockedSources(std::int64_t now_us) const {
  return static_cast<int>(std::count_if(sources_.begin(), sources_.end(), [&](const auto& s) {
    return now_us < s.second.locked_until_us;
  }));
}

void PairingCode::forgetOldSources(std::int64_t now_us) {
  for (auto it = sources_.begin(); it != sources_.end();) {
    if (now_us - it->second.locked_until_us >= kForgetUs)
      it = sources_.erase(it);
    else
      ++it;
  }
}

PairingCode::Check PairingCode::check(const std::string& source, const std::string& code,
                                      std::int64_t now_us) {
  Check out;
  if (!isOpen(now_us)) {
    code_.clear();
    return out;  // Closed
  }
  auto found = sources_.find(source);
  if (found != sources_.end() && now_us < found->second.locked_until_us) {
    out.verdict = Verdict::LockedOut;
    out.retry_in_s = static_cast<double>(found->second.locked_until_us - now_us) * 1e-6;
    return out;
  }
  if (code.size() == 6 && constantTimeEqual(code, code_)) {
    out.verdict = Verdict::Right;
    return out;
  }
  out.verdict = Verdict::Wrong;
  // Every address that guessed is remembered: their number per window is bounded by
  // max_failures, so the map stays small; old entries go when a window opens.
  Source& s = sources_[source];
  ++s.failures;
  const double lockout_s =
      std::min(kMaxLockoutS, params_.lockout_s * std::ldexp(1.0, std::min(s.failures - 1, 30)));
  s.locked_until_us = now_us + static_cast<std::int64_t>(lockout_s * 1e6);
  out.retry_in_s = lockout_s;
  if (++window_failures_ >= params_.max_failures) {
    code_.clear();
    out.closed_window = true;
    spdlog::warn(
        "{} wrong pairing codes in this window: pairing closed until an operator opens a new "
        "window (roomcast-editor --pair-window, SIGUSR1 or the dashboard)",
        window_failures_);
  }
  return out;
}

void PairingCode::consume(const std::string& source) {
  code_.clear();  // one window pairs one device
  sources_.erase(source);
}

}  // namespace roomcast::editor

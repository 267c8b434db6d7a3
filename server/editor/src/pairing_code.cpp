#include "roomcast/editor/pairing_code.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"

namespace roomcast::editor {

PairingCode::Params PairingCode::Params::fromConfig(const EditorSection& editor) {
  Params p;
  p.code_s = editor.pairing_code_s;
  p.max_failures = editor.pairing_max_failures;
  p.lockout_s = editor.pairing_lockout_s;
  p.listen_port = editor.listen_port;
  return p;
}

void PairingCode::refresh(std::int64_t now_us) {
  if (now_us < locked_until_us_) return;
  if (!code_.empty() && now_us < expires_us_) return;
  if (locked_until_us_ != 0) {
    locked_until_us_ = 0;
    failures_ = 0;
  }
  code_ = randomDigits(6);
  expires_us_ = now_us + static_cast<std::int64_t>(params_.code_s * 1e6);
  spdlog::info(
      "Pairing code {} for handhelds, valid {:.0f} s: roomcast-handheld --pair {} "
      "--editor HOST:{}",
      code_, params_.code_s, code_, params_.listen_port);
}

std::string PairingCode::current(std::int64_t now_us) {
  refresh(now_us);
  return shown(now_us);
}

double PairingCode::pausedForS(std::int64_t now_us) const {
  return paused(now_us) ? static_cast<double>(locked_until_us_ - now_us) * 1e-6 : 0.0;
}

double PairingCode::expiresInS(std::int64_t now_us) const {
  if (paused(now_us) || code_.empty()) return 0.0;
  return std::max(0.0, static_cast<double>(expires_us_ - now_us) * 1e-6);
}

bool PairingCode::check(const std::string& code, std::int64_t now_us) {
  refresh(now_us);
  if (code.size() == 6 && constantTimeEqual(code, code_)) return true;
  if (++failures_ >= params_.max_failures) {
    locked_until_us_ = now_us + static_cast<std::int64_t>(params_.lockout_s * 1e6);
    code_.clear();
    spdlog::warn("{} wrong pairing codes: pairing paused for {:.0f} s, then a new code", failures_,
                 params_.lockout_s);
  }
  return false;
}

void PairingCode::consume() {
  failures_ = 0;
  code_.clear();  // one code pairs one device
}

}  // namespace roomcast::editor

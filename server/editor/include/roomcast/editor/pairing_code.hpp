#pragma once
// PairingCode: the six-digit code a handheld pairs with (shown on the editor's console and
// dashboard). One code is valid for code_s and pairs one device; max_failures wrong codes in a
// row pause pairing for lockout_s (no code is shown or accepted meanwhile), and a fresh code is
// made when the pause ends. A new code is logged with the command that pairs with it.
//
// Pure bookkeeping on the monotonic times it is given (EditorTime::mono_us) apart from the
// random digits. Lifecycle: construct with the editor section's limits; current() makes the
// first code. Not thread-safe: the PeerAuthenticator calls it under the EditorCore's mutex.

#include <cstdint>
#include <string>

#include "roomcast/common/room_config.hpp"

namespace roomcast::editor {

class PairingCode {
 public:
  struct Params {
    double code_s = 300.0;    // editor.pairing_code_s
    int max_failures = 5;     // editor.pairing_max_failures
    double lockout_s = 60.0;  // editor.pairing_lockout_s
    int listen_port = 7700;   // for the log line's command
    static Params fromConfig(const EditorSection& editor);
  };

  explicit PairingCode(Params params) : params_(params) {}

  // The code valid at `now_us` (one is made when none is); "" while pairing is paused.
  std::string current(std::int64_t now_us);
  bool paused(std::int64_t now_us) const { return now_us < locked_until_us_; }
  // Seconds left of the pause (0 when not paused), and of the current code (0 when paused or
  // when there is none).
  double pausedForS(std::int64_t now_us) const;
  double expiresInS(std::int64_t now_us) const;
  // The code shown at `now_us` without making one ("" while paused or before the first).
  std::string shown(std::int64_t now_us) const { return paused(now_us) ? std::string() : code_; }

  // A device sent `code` while pairing is not paused: true when it is the current code. A
  // wrong one counts; the max_failures-th in a row pauses pairing (and drops the code).
  bool check(const std::string& code, std::int64_t now_us);
  // The current code paired a device: it is used up (current() makes the next one).
  void consume();

 private:
  void refresh(std::int64_t now_us);

  Params params_;
  std::string code_;
  std::int64_t expires_us_ = 0;
  std::int64_t locked_until_us_ = 0;
  int failures_ = 0;
};

}  // namespace roomcast::editor

#pragma once
// PairingCode: when handhelds may pair, and with which six-digit code. Pairing is closed
// until an operator opens a window (roomcast-editor --pair-window, SIGUSR1, the dashboard's
// button): open() makes a fresh code valid for code_s. The window closes when it expires,
// when a device paired (one pairing per window: the operator opens one per device), or when
// max_failures wrong codes were tried in it. A wrong code also locks its source address out
// for lockout_s, doubled with each further wrong code of that address (at most a day); a
// locked-out or closed request is refused without looking at its code, so whatever a
// guesser sends, at most max_failures codes are compared per window. An address is forgiven
// when it pairs, or a day after its lockout ended.
//
// Pure bookkeeping on the monotonic times it is given (EditorTime::mono_us) apart from the
// random digits; it logs only the window's closing (never the code). Not thread-safe: the
// PeerAuthenticator calls it under the EditorCore's mutex.

#include <cstdint>
#include <map>
#include <string>

#include "roomcast/common/room_config.hpp"

namespace roomcast::editor {

class PairingCode {
 public:
  struct Params {
    double code_s = 300.0;   // editor.pairing_code_s: how long a window stays open
    int max_failures = 5;    // editor.pairing_max_failures: wrong codes per window (<= 20)
    double lockout_s = 5.0;  // editor.pairing_lockout_s: a source's first lockout
    static Params fromConfig(const EditorSection& editor);
  };
  static constexpr double kMaxLockoutS = 86400.0;  // a source's lockout stops doubling here

  enum class Verdict {
    Right,      // the window's code: pair, then consume()
    Closed,     // no window is open
    LockedOut,  // this source's lockout has not ended
    Wrong,      // a wrong (or malformed) code: counted, the source locked out
  };
  struct Check {
    Verdict verdict = Verdict::Closed;
    double retry_in_s = 0;       // LockedOut / Wrong: when this source may try again
    bool closed_window = false;  // Wrong: this code was the window's last allowed one
  };

  explicit PairingCode(Params params) : params_(params) {}

  // Opens a window with a fresh code valid for code_s from `now_us` (replacing the code of a
  // window already open, and its count of wrong codes); returns the code.
  std::string open(std::int64_t now_us);
  bool isOpen(std::int64_t now_us) const { return !code_.empty() && now_us < expires_us_; }
  // The open window's code, "" when closed.
  std::string shown(std::int64_t now_us) const { return isOpen(now_us) ? code_ : std::string(); }
  // Seconds left of the open window (0 when closed).
  double expiresInS(std::int64_t now_us) const;
  // Wrong codes tried in the current (or last) window.
  int wrongCodes() const { return window_failures_; }
  // Source addresses locked out at `now_us`.
  int lockedSources(std::int64_t now_us) const;
  const Params& params() const { return params_; }

  // A device at `source` (its address without port) sent `code`.
  Check check(const std::string& source, const std::string& code, std::int64_t now_us);
  // The window's code paired a device from `source`: the window closes and the source's
  // wrong codes are forgiven.
  void consume(const std::string& source);

 private:
  struct Source {
    int failures = 0;
    std::int64_t locked_until_us = 0;
  };
  void forgetOldSources(std::int64_t now_us);

  Params params_;
  std::string code_;
  std::int64_t expires_us_ = 0;
  int window_failures_ = 0;
  std::map<std::string, Source> sources_;
};

}  // namespace roomcast::editor

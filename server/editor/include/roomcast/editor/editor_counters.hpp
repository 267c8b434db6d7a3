#pragma once
// EditorCounters: what the editor core counts over its lifetime (for /api/state, /metrics,
// the evals and tests). One instance lives in the EditorCore; its components borrow it and
// count under the core's mutex.

#include <cstdint>

namespace roomcast::editor {

struct EditorCounters {
  std::uint64_t peers_accepted = 0;
  std::uint64_t protocol_errors = 0;  // peers closed for a message out of place
  std::uint64_t rejected_values = 0;  // messages with bad values (not closed)
  std::uint64_t clock_pongs = 0;
  std::uint64_t hints_sent = 0;
  std::uint64_t stream_controls = 0;
  std::uint64_t handshake_timeouts = 0;
  std::uint64_t motion_vectors = 0;
  std::uint64_t ingress_bytes = 0;        // all peers, since start
  std::uint64_t auth_ok = 0;              // peers that proved their key
  std::uint64_t auth_failures = 0;        // wrong proof, unknown device or camera, no key here
  std::uint64_t unauthenticated = 0;      // closed for a hello without authentication
  std::uint64_t pairings = 0;             // handhelds paired
  std::uint64_t pairing_failures = 0;     // PairRequests refused (closed, locked out, wrong code)
  std::uint64_t pairing_wrong_codes = 0;  // wrong codes compared (<= max_failures per window)
  std::uint64_t flood_closed = 0;         // peers closed for exceeding editor.max_*_per_s
  std::uint64_t operator_actions = 0;     // operator commands applied (POST /api/operator)
  std::uint64_t operator_refused = 0;     // malformed, unknown camera, camera offline
  std::uint64_t enrolments = 0;           // click-to-enrol requests sent to a worker
  std::uint64_t enrol_refused = 0;        // malformed, unknown camera, offline, outside
};

}  // namespace roomcast::editor

#pragma once
// The wire contract's version (proto/roomcast.proto, "Versions"): every first message of a
// session carries it (AuthResponse, PairRequest, WorkerHello, HandheldHello) and so does the
// editor's AuthChallenge, and each side refuses a peer of another version with a sentence
// naming both. A peer built before the field existed sends 0 and is refused the same way.
// Pure functions, callable from any thread.

#include <cstdint>
#include <string>
#include <string_view>

namespace roomcast {

// 2: the authentication proofs are bound to the TLS channel (exported keying material).
constexpr std::uint32_t kProtocolVersion = 2;

// "" when `theirs` is kProtocolVersion; else why the session cannot go on, naming both sides
// and both versions, e.g. "the worker speaks protocol version 1, this editor speaks 2: run the
// same roomcast release on both". `them` / `us` name the roles ("worker", "editor").
std::string protocolVersionProblem(std::uint32_t theirs, std::string_view them,
                                   std::string_view us);

}  // namespace roomcast

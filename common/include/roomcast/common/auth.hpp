#pragma once
// The authentication primitives of the wire contract (see the "Authentication" section of
// proto/roomcast.proto): HMAC-SHA256 proofs of the mutual challenge-response, random nonces
// and tokens (OpenSSL), constant-time comparison, hex, and secret files (room secret,
// handheld tokens) that refuse to be used when other users may read or change them.
// Pure functions, callable from any thread; only the file functions touch the disk.

#include <cstddef>
#include <string>

namespace roomcast {

constexpr std::size_t kAuthNonceBytes = 32;  // AuthChallenge.nonce, AuthResponse.counter_nonce
constexpr std::size_t kMinSecretBytes = 16;  // shorter room secrets are refused

std::string hmacSha256(const std::string& key, const std::string& data);
// `binding` is the TLS channel binding of the connection (tlsChannelBinding(), 32 bytes), ""
// on plain TCP: with TLS a proof is valid on its own TLS session only.
// The client's proof: HMAC(key, "roomcast-v1" || role || identity || nonce || counter_nonce ||
// binding).
std::string clientAuthMac(const std::string& key, const std::string& role,
                          const std::string& identity, const std::string& nonce,
                          const std::string& counter_nonce, const std::string& binding = "");
// The editor's proof: HMAC(key, "roomcast-v1-editor" || identity || counter_nonce || nonce ||
// binding).
std::string editorAuthMac(const std::string& key, const std::string& identity,
                          const std::string& counter_nonce, const std::string& nonce,
                          const std::string& binding = "");
std::string randomBytes(std::size_t count);
// A uniformly random decimal code of `digits` digits ("042917").
std::string randomDigits(int digits);
bool constantTimeEqual(const std::string& a, const std::string& b);

std::string toHex(const std::string& bytes);
// "" and ok=false for odd lengths or non-hex characters.
std::string fromHex(const std::string& hex, bool& ok);

// True for 127.0.0.0/8, ::1 and "localhost".
bool isLoopbackHost(const std::string& host);

// "" when `path` may hold a secret: a regular file, not readable or writable by others and
// not writable by its group (mode 0600 or 0640); else the reason, naming the path and the fix.
std::string secretFileProblem(const std::string& path);
// Reads a secret file (trailing newlines stripped: `echo` writes one). Throws
// std::runtime_error naming the path: missing, unreadable, insecure mode, shorter than
// `min_bytes`.
std::string readSecretFile(const std::string& path, std::size_t min_bytes = kMinSecretBytes);
// Writes `content` to `path` with mode 0600 (parent folders made 0700 when missing), through
// a new temporary file "<path>.tmp" (O_CREAT|O_EXCL|O_NOFOLLOW: a symlink or file planted
// there is removed, never followed or reused) renamed into place. Throws std::runtime_error
// naming the path.
void writeSecretFile(const std::string& path, const std::string& content);

}  // namespace roomcast

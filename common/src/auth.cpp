#include "roomcast/common/auth.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/crypto.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace roomcast {

std::string hmacSha256(const std::string& key, const std::string& data) {
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
       reinterpret_cast<const unsigned char*>(data.data()), data.size(), out, &len);
  return std::string(reinterpret_cast<const char*>(out), len);
}

std::string clientAuthMac(const std::string& key, const std::string& role,
                          const std::string& identity, const std::string& nonce,
                          const std::string& counter_nonce, const std::string& binding) {
  return hmacSha256(key, "roomcast-v1" + role + identity + nonce + counter_nonce + binding);
}

std::string editorAuthMac(const std::string& key, const std::string& identity,
                          const std::string& counter_nonce, const std::string& nonce,
                          const std::string& binding) {
  return hmacSha256(key, "roomcast-v1-editor" + identity + counter_nonce + nonce + binding);
}

std::string randomBytes(std::size_t count) {
  std::string out(count, '\0');
  if (RAND_bytes(reinterpret_cast<unsigned char*>(out.data()), static_cast<int>(count)) != 1)
    throw std::runtime_error("OpenSSL RAND_bytes failed: no randomness");
  return out;
}

std::string randomDigits(int digits) {
  std::string out;
  while (static_cast<int>(out.size()) < digits) {
    const auto b = static_cast<unsigned char>(randomBytes(1)[0]);
    if (b >= 250) continue;  // 250 = 25 * 10: rejection keeps every digit equally likely
    out.push_back(static_cast<char>('0' + b % 10));
  }
  return out;
}

bool constantTimeEqual(const std::string& a, const std::string& b) {
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::string toHex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out.push_back(digits[c >> 4]);
    out.push_back(digits[c & 15]);
  }
  return out;
}

std::string fromHex(const std::string& hex, bool& ok) {
  ok = false;
  if (hex.size() % 2) return {};
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = nibble(hex[i]), lo = nibble(hex[i + 1]);
    if (hi < 0 || lo < 0) return {};
    out.push_back(static_cast<char>(hi * 16 + lo));
  }
  ok = true;
  return out;
}

bool isLoopbackHost(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

std::string secretFileProblem(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return fmt::format("{}: {}", path, std::strerror(errno));
  if (!S_ISREG(st.st_mode)) return path + ": not a regular file";
  const unsigned mode = st.st_mode & 07777;
  if (mode & (S_IRWXO | S_IWGRP))
    return fmt::format(
        "{}: mode {:04o} lets other users read or change the secret; run chmod 600 {} (or 640 "
        "with a group that only the services share)",
        path, mode, path);
  return "";
}

std::string readSecretFile(const std::string& path, std::size_t min_bytes) {
  if (auto problem = secretFileProblem(path); !problem.empty()) throw std::runtime_error(problem);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read: " + std::strerror(errno));
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // A key file written with `echo` ends in a newline that is not part of the key.
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  if (s.size() < min_bytes)
    throw std::runtime_error(fmt::format(
        "{}: {} bytes, a secret needs at least {} (e.g. head -c 32 /dev/urandom | base64 > {})",
        path, s.size(), min_bytes, path));
  return s;
}

void writeSecretFile(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  if (p.has_parent_path() && !fs::exists(p.parent_path(), ec)) {
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw std::runtime_error(path + ": cannot create its folder: " + ec.message());
    ::chmod(p.parent_path().c_str(), 0700);
  }
  // The temporary file is always a new one: O_EXCL|O_NOFOLLOW never follows a symlink or
  // reuses a file planted at its name (whose mode or owner another user chose). One left by
  // a crash, or planted, is removed (unlink takes a symlink itself, not its target) and the
  // creation tried once more; a second failure is an error.
  const std::string tmp = path + ".tmp";
  const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;
  int fd = ::open(tmp.c_str(), flags, 0600);
  if (fd < 0 && errno == EEXIST && ::unlink(tmp.c_str()) == 0)
    fd = ::open(tmp.c_str(), flags, 0600);
  if (fd < 0)
    throw std::runtime_error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  ::fchmod(fd, 0600);  // the umask may have taken bits, never add any
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(path + ": cannot write: " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot write: " + why);
  }
}

}  // namespace roomcast

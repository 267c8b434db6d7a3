#include "roomcast/common/tls.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include "roomcast/common/auth.hpp"

namespace roomcast {

namespace asio = boost::asio;
namespace ssl = boost::asio::ssl;
using boost::system::error_code;

namespace {

std::string opensslError() {
  const unsigned long e = ERR_get_error();
  if (e == 0) return "unknown OpenSSL error";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  ERR_clear_error();
  return buf;
}

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};

}  // namespace

std::string normalizeFingerprint(const std::string& text) {
  std::string hex;
  for (char c : text) {
    if (c == ':' || c == ' ' || c == '-') continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) return {};
    hex += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return hex.size() == 64 ? hex : std::string();
}

std::string certificateFingerprint(X509* certificate) {
  if (!certificate) return {};
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (X509_digest(certificate, EVP_sha256(), md, &len) != 1) return {};
  return toHex(std::string(reinterpret_cast<const char*>(md), len));
}

std::string certificateFileFingerprint(const std::string& pem_file) {
  std::unique_ptr<BIO, BioFree> bio(BIO_new_file(pem_file.c_str(), "r"));
  if (!bio) throw std::runtime_error(pem_file + ": cannot read the certificate");
  std::unique_ptr<X509, X509Free> cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert)
    throw std::runtime_error(pem_file + ": not a PEM certificate (" + opensslError() + ")");
  return certificateFingerprint(cert.get());
}

bool ensureSelfSignedCertificate(const std::string& cert_file, const std::string& key_file,
                                 const std::vector<std::string>& names, int valid_days) {
  if (names.empty()) throw std::runtime_error(cert_file + ": no name for the certificate");
  const std::string& common_name = names.front();
  namespace fs = std::filesystem;
  std::error_code fec;
  const bool have_cert = fs::exists(cert_file, fec);
  const bool have_key = fs::exists(key_file, fec);
  if (have_cert && have_key) return false;
  if (have_cert != have_key)
    throw std::runtime_error((have_cert ? key_file : cert_file) + ": missing while " +
                             (have_cert ? cert_file : key_file) +
                             " exists; remove it too to have a new certificate made, or give "
                             "the matching file");
  for (const auto& p : {cert_file, key_file}) {
    const auto parent = fs::path(p).parent_path();
    if (!parent.empty() && !fs::exists(parent, fec) && !fs::create_directories(parent, fec))
      throw std::runtime_error(p + ": cannot create the folder: " + fec.message());
  }

  std::unique_ptr<EVP_PKEY, PkeyFree> key(EVP_EC_gen("P-256"));
  if (!key) throw std::runtime_error(key_file + ": cannot generate a key: " + opensslError());
  std::unique_ptr<X509, X509Free> cert(X509_new());
  X509_set_version(cert.get(), 2);
  const std::string serial = randomBytes(16);
  BIGNUM* bn = BN_bin2bn(reinterpret_cast<const unsigned char*>(serial.data()),
                         static_cast<int>(serial.size()), nullptr);
  BN_clear_bit(bn, 127);  // positive
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(valid_days) * 86400L);
  X509_set_pubkey(cert.get(), key.get());
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("roomcast"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1,
                             0);
  X509_set_issuer_name(cert.get(), name);
  X509V3_CTX v3;
  X509V3_set_ctx_nodb(&v3);
  X509V3_set_ctx(&v3, cert.get(), cert.get(), nullptr, nullptr, 0);
  std::string san;
  for (const auto& n : names) {
    boost::system::error_code aec;
    asio::ip::make_address(n, aec);
    san += (san.empty() ? "" : ",") + std::string(aec ? "DNS:" : "IP:") + n;
  }
  for (const auto& [nid, value] :
       {std::pair{NID_subject_alt_name, san},
        std::pair{NID_basic_constraints, std::string("critical,CA:FALSE")}}) {
    if (X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &v3, nid, value.c_str())) {
      X509_add_ext(cert.get(), ext, -1);
      X509_EXTENSION_free(ext);
    }
  }
  if (X509_sign(cert.get(), key.get(), EVP_sha256()) == 0)
    throw std::runtime_error(cert_file + ": cannot sign the certificate: " + opensslError());

  // The key: created exclusively with mode 0600, so it is never readable by others.
  const int fd = ::open(key_file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error(key_file + ": cannot create: " + std::strerror(errno));
  FILE* kf = ::fdopen(fd, "w");
  if (!kf || PEM_write_PrivateKey(kf, key.get(), nullptr, nullptr, 0, nullptr, nullptr) != 1 ||
      std::fclose(kf) != 0) {
    if (!kf) ::close(fd);
    std::error_code ignored;
    fs::remove(key_file, ignored);
    throw std::runtime_error(key_file + ": cannot write the key");
  }
  FILE* cf = std::fopen(cert_file.c_str(), "w");
  if (!cf || PEM_write_X509(cf, cert.get()) != 1 || std::fclose(cf) != 0) {
    std::error_code ignored;
    fs::remove(key_file, ignored);
    fs::remove(cert_file, ignored);
    throw std::runtime_error(cert_file + ": cannot write the certificate");
  }
  ::chmod(cert_file.c_str(), 0644);
  return true;
}

std::shared_ptr<ssl::context> makeTlsServerContext(const std::string& cert_file,
                                                   const std::string& key_file) {
  if (const std::string problem = secretFileProblem(key_file); !problem.empty())
    throw std::runtime_error(problem);
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  SSL_CTX_set_min_proto_version(ctx->native_handle(), TLS1_2_VERSION);
  ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                   ssl::context::no_sslv3 | ssl::context::single_dh_use);
  error_code ec;
  ctx->use_certificate_chain_file(cert_file, ec);
  if (ec) throw std::runtime_error(cert_file + ": not a usable certificate: " + tlsErrorText(ec));
  ctx->use_private_key_file(key_file, ssl::context::pem, ec);
  if (ec) throw std::runtime_error(key_file + ": not a usable key: " + tlsErrorText(ec));
  if (SSL_CTX_check_private_key(ctx->native_handle()) != 1)
    throw std::runtime_error(key_file + ": the key does not belong to the certificate " +
                             cert_file);
  return ctx;
}

std::shared_ptr<ssl::context> makeTlsClientContext() {
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_client);
  SSL_CTX_set_min_proto_version(ctx->native_handle(), TLS1_2_VERSION);
  error_code ec;
  ctx->set_default_verify_paths(ec);  // without a pin: the host's CA store
  return ctx;
}

bool looksLikeTlsRecord(const std::uint8_t* bytes, std::size_t size) {
  if (size < 2) return size == 1 && bytes[0] >= 20 && bytes[0] <= 23;
  return bytes[0] >= 20 && bytes[0] <= 23 && bytes[1] == 3;
}

std::string tlsChannelBinding(MaybeTlsStream& stream) {
  if (!stream.isTls()) return {};
  SSL* ssl = stream.tls()->native_handle();
  if (!ssl || !SSL_is_init_finished(ssl)) return {};
  std::string out(kTlsBindingBytes, '\0');
  if (SSL_export_keying_material(ssl, reinterpret_cast<unsigned char*>(out.data()), out.size(),
                                 kTlsBindingLabel, std::strlen(kTlsBindingLabel), nullptr, 0,
                                 0) != 1)
    return {};
  return out;
}

std::string tlsErrorText(const error_code& ec) {
  if (ec == asio::error::eof || ec == ssl::error::stream_truncated)
    return "the peer closed the connection";
  std::string text = ec.message();
  // Asio's message for SSL errors is OpenSSL's reason ("wrong version number"); keep it short.
  if (const auto paren = text.find(" (SSL routines"); paren != std::string::npos)
    text.resize(paren);
  return text;
}

void asyncTlsClientHandshake(
    std::shared_ptr<MaybeTlsStream> stream, const std::string& host,
    const TlsClientOptions& options,
    std::function<void(const std::string& error, const std::string& fingerprint, bool refused)>
        handler) {
  struct Verify {
    std::string pin, seen, host;
    bool certificate_seen = false, pin_mismatch = false, untrusted = false, wrong_name = false;
    std::string untrusted_reason;
  };
  auto v = std::make_shared<Verify>();
  v->pin = options.fingerprint;
  v->host = host;
  auto* tls = stream->tls();
  error_code ignored;
  boost::system::error_code aec;
  asio::ip::make_address(host, aec);
  if (aec) SSL_set_tlsext_host_name(tls->native_handle(), host.c_str());  // SNI: names only
  tls->set_verify_mode(ssl::verify_peer, ignored);
  tls->set_verify_callback(
      [v, name_check = ssl::host_name_verification(host)](bool preverified,
                                                          ssl::verify_context& ctx) mutable {
        X509_STORE_CTX* store = ctx.native_handle();
        const int depth = X509_STORE_CTX_get_error_depth(store);
        v->certificate_seen = true;
        v->seen = certificateFingerprint(X509_STORE_CTX_get0_cert(store));
        if (!v->pin.empty()) {
          // With a pin the leaf's fingerprint is the whole trust: the chain and the name do
          // not matter (a self-signed certificate is the usual case).
          if (depth > 0) return true;
          if (v->seen != v->pin) {
            v->pin_mismatch = true;
            return false;
          }
          return true;
        }
        if (!preverified) {
          v->untrusted = true;
          v->untrusted_reason = X509_verify_cert_error_string(X509_STORE_CTX_get_error(store));
          return false;
        }
        if (depth == 0 && !name_check(preverified, ctx)) {
          v->wrong_name = true;
          return false;
        }
        return true;
      },
      ignored);
  tls->async_handshake(
      ssl::stream_base::client, [stream, v, handler = std::move(handler)](const error_code& ec) {
        if (!ec) return handler("", v->seen, false);
        std::string why;
        if (v->pin_mismatch) {
          why = "the editor's TLS certificate has SHA-256 fingerprint " + v->seen +
                ", not the pinned " + v->pin +
                ": refusing (another editor, a new certificate, or someone in between)";
        } else if (v->untrusted) {
          why = "the editor's TLS certificate (SHA-256 " + v->seen +
                ") is not trusted by this "
                "host's CA store (" +
                v->untrusted_reason +
                "): if it matches the fingerprint the "
                "editor logs, pin it with --tls-fingerprint " +
                v->seen;
        } else if (v->wrong_name) {
          why = "the editor's TLS certificate (SHA-256 " + v->seen + ") is not for " + v->host +
                ": connect by the name in the certificate, or pin it with --tls-fingerprint";
        } else if (!v->certificate_seen) {
          why = "no TLS from the editor (" + tlsErrorText(ec) +
                "): is it a plain editor? Set editor.tls in its room file, or drop --tls";
        } else {
          why = "TLS handshake failed: " + tlsErrorText(ec);
        }
        handler(why, v->seen, v->pin_mismatch || v->untrusted || v->wrong_name);
      });
}

}  // namespace roomcast

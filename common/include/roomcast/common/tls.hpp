#pragma once
// Optional TLS under every roomcast channel (Asio SSL over OpenSSL): the certificate files
// and their SHA-256 fingerprint, a self-signed certificate for rooms without a CA, the
// contexts of both sides, one stream type that is either plain TCP or TLS (so every session
// class keeps one code path), and the two handshakes:
//
// - Server (editor): asyncTlsServerAccept() peeks the first byte the client sends. A TLS
//   ClientHello starts with 0x16 (a handshake record); anything else is a plain client,
//   which gets `plain_reply` in plain bytes (a framed Error, an HTTP 400) and is closed:
//   that connection only, with a one-line reason.
// - Client (worker, handheld): asyncTlsClientHandshake() trusts either a pinned certificate
//   fingerprint (then the chain and the name do not matter: the pin is the trust) or, without
//   a pin, the host's CA store (/etc/ssl/certs) and the editor's host name. Its error says
//   which check failed and shows the fingerprint seen, so a user can compare it with the one
//   the editor logs and pin it.
//
// Plain peers that meet TLS are recognised on the other side too: a plain connection whose
// first bytes are a TLS record header is closed by FramedConnection (looksLikeTlsRecord()).
//
// Threads: the free functions are pure or touch only the named files; the handshakes run
// their handler on the stream's executor. A context must outlive its streams.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>  // Boost 1.74 asio/awaitable.hpp uses std::exchange without it
#include <vector>

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>

namespace roomcast {

// 64 lowercase hex digits from "AB:CD:...", "abcd..." (any case, ':' or spaces between
// bytes); "" when it is not a SHA-256 fingerprint.
std::string normalizeFingerprint(const std::string& text);
// SHA-256 of the certificate's DER encoding, 64 lowercase hex digits ("" for nullptr).
std::string certificateFingerprint(::X509* certificate);
// The fingerprint of the first certificate of a PEM file. Throws std::runtime_error naming it.
std::string certificateFileFingerprint(const std::string& pem_file);

// When both files are absent, writes a self-signed certificate (ECDSA P-256, SHA-256, valid
// `valid_days`, CN names[0], subjectAltName every name: DNS names and IP addresses) to
// cert_file (0644) and its key to
// key_file (0600, created exclusively); returns true. Both present: nothing, false. One of
// them alone: throws (a key without its certificate is not replaced silently). Throws
// std::runtime_error naming the path on any failure.
bool ensureSelfSignedCertificate(const std::string& cert_file, const std::string& key_file,
                                 const std::vector<std::string>& names, int valid_days = 3650);

// The editor's context: TLS 1.2 or newer, the certificate chain and key (the key file must
// not be readable by others: secretFileProblem()). Throws std::runtime_error naming the file.
std::shared_ptr<boost::asio::ssl::context> makeTlsServerContext(const std::string& cert_file,
                                                                const std::string& key_file);
// A client context: TLS 1.2 or newer, the host's default CA store.
std::shared_ptr<boost::asio::ssl::context> makeTlsClientContext();

// True when `bytes` start like a TLS record (content type 20..23, version 3.x): what a TLS
// client sends first. A roomcast frame cannot start so (that length is > 256 MiB).
bool looksLikeTlsRecord(const std::uint8_t* bytes, std::size_t size);

// The client's TLS choice (--tls, --tls-fingerprint).
struct TlsClientOptions {
  bool enabled = false;
  std::string fingerprint;  // normalised pin; "" = trust the CA store and the host name
};

// The lowest layer of a stream: the socket itself, or a Beast tcp_stream's socket.
inline boost::asio::ip::tcp::socket& lowestSocket(boost::asio::ip::tcp::socket& s) {
  return s;
}
template <class Stream>
auto lowestSocket(Stream& s) -> decltype(s.socket()) {
  return s.socket();
}

// A byte stream that is either plain `NextLayer` (a tcp::socket, a Beast tcp_stream) or TLS
// over it, chosen at construction. It meets Asio's AsyncReadStream / AsyncWriteStream with
// completion handlers (what async_read, async_write and Beast's parsers pass), so a session
// class is written once for both. Not copyable; movable.
template <class NextLayer>
class BasicMaybeTlsStream {
 public:
  using next_layer_type = NextLayer;
  using executor_type = typename NextLayer::executor_type;
  using tls_type = boost::asio::ssl::stream<NextLayer>;

  explicit BasicMaybeTlsStream(NextLayer next) : plain_(std::move(next)) {}
  BasicMaybeTlsStream(NextLayer next, boost::asio::ssl::context& context)
      : tls_(std::make_unique<tls_type>(std::move(next), context)) {}

  bool isTls() const { return tls_ != nullptr; }
  tls_type* tls() { return tls_.get(); }
  NextLayer& next() { return tls_ ? tls_->next_layer() : *plain_; }
  boost::asio::ip::tcp::socket& socket() { return lowestSocket(next()); }
  executor_type get_executor() { return next().get_executor(); }

  template <class Buffers, class Handler>
  void async_read_some(const Buffers& buffers, Handler&& handler) {
    if (tls_)
      tls_->async_read_some(buffers, std::forward<Handler>(handler));
    else
      plain_->async_read_some(buffers, std::forward<Handler>(handler));
  }
  template <class Buffers, class Handler>
  void async_write_some(const Buffers& buffers, Handler&& handler) {
    if (tls_)
      tls_->async_write_some(buffers, std::forward<Handler>(handler));
    else
      plain_->async_write_some(buffers, std::forward<Handler>(handler));
  }

 private:
  std::optional<NextLayer> plain_;
  std::unique_ptr<tls_type> tls_;
};

using MaybeTlsStream = BasicMaybeTlsStream<boost::asio::ip::tcp::socket>;

// Channel binding (proto/roomcast.proto, "Authentication"): 32 bytes of keying material
// exported from the TLS session (RFC 5705 / RFC 8446 exporter, label kTlsBindingLabel, no
// context), the same on both ends of one TLS session and different on any other, so proofs
// that cover it cannot be relayed from one TLS session into another. "" for a plain stream
// (plain TCP stays relayable) and for a TLS stream whose handshake has not completed.
constexpr const char* kTlsBindingLabel = "EXPORTER-roomcast-auth";
constexpr std::size_t kTlsBindingBytes = 32;
std::string tlsChannelBinding(MaybeTlsStream& stream);

// Describes a failed TLS handshake in one line (OpenSSL's reason, e.g. "wrong version number").
std::string tlsErrorText(const boost::system::error_code& ec);

// Server side, see the header comment. handler("") after a completed handshake, else
// handler(reason) with the socket closed. `timeout` bounds the whole accept.
template <class NextLayer>
void asyncTlsServerAccept(std::shared_ptr<BasicMaybeTlsStream<NextLayer>> stream,
                          std::chrono::milliseconds timeout, std::string plain_reply,
                          std::function<void(const std::string& error)> handler) {
  namespace asio = boost::asio;
  using boost::system::error_code;
  struct State {
    asio::steady_timer timer;
    std::function<void(const std::string&)> handler;
    std::string plain_reply;
    bool done = false;
    bool drained = false;
    std::string drained_reason;
    std::array<char, 1024> discard{};
    explicit State(asio::any_io_executor ex) : timer(ex) {}
  };
  auto st = std::make_shared<State>(stream->get_executor());
  st->handler = std::move(handler);
  st->plain_reply = std::move(plain_reply);
  auto finish = [stream, st](const std::string& error) {
    if (st->done) return;
    st->done = true;
    st->timer.cancel();
    if (!error.empty()) {
      error_code ignored;
      stream->socket().close(ignored);
    }
    st->handler(error);
  };
  st->timer.expires_after(timeout);
  st->timer.async_wait([stream, st, finish, timeout](const error_code& ec) {
    if (ec || st->done) return;
    finish(st->drained ? st->drained_reason
                       : "no TLS handshake within " + std::to_string(timeout.count()) + " ms");
  });
  stream->socket().async_wait(
      asio::socket_base::wait_read, [stream, st, finish](const error_code& ec) {
        if (st->done) return;
        if (ec) return finish(ec.message());
        std::array<std::uint8_t, 3> first{};
        error_code pec;
        const std::size_t n =
            stream->socket().receive(asio::buffer(first), asio::socket_base::message_peek, pec);
        if (pec || n == 0) return finish(pec ? pec.message() : "closed before the TLS handshake");
        if (first[0] != 0x16) {
          // A plain client: tell it in its own language, then close. Closing with its bytes
          // unread would send a reset that can destroy the reply before the client reads it,
          // so shut down our side and drain until it closes (bounded by the timer).
          st->drained = true;
          st->drained_reason = "a plain (non-TLS) client on this TLS port";
          asio::async_write(stream->socket(), asio::buffer(st->plain_reply),
                            [stream, st, finish](const error_code& wec, std::size_t) {
                              if (wec) return finish(st->drained_reason);
                              error_code ignored;
                              stream->socket().shutdown(asio::socket_base::shutdown_send, ignored);
                              auto drain = std::make_shared<std::function<void()>>();
                              *drain = [stream, st, finish, drain] {
                                stream->socket().async_read_some(
                                    asio::buffer(st->discard),
                                    [st, finish, drain](const error_code& rec, std::size_t) {
                                      if (rec || st->done) {
                                        *drain = nullptr;            // break the cycle
                                        finish(st->drained_reason);  // no-op once done
                                        return;
                                      }
                                      (*drain)();
                                    });
                              };
                              (*drain)();
                            });
          return;
        }
        stream->tls()->async_handshake(
            asio::ssl::stream_base::server, [stream, st, finish](const error_code& hec) {
              finish(hec ? "TLS handshake failed: " + tlsErrorText(hec) : std::string());
            });
      });
}

// Client side, see the header comment. `host` is the name or address connected to (for the
// SNI and, without a pin, the name check). handler(error, fingerprint seen, refused):
// `refused` when the editor's certificate was seen and failed a check (a pin that differs, an
// untrusted chain, another name) — the same editor will fail it again, so a client need not
// retry; false for every other failure (the connection closed or reset mid-handshake, no TLS
// from the editor, a timeout), which an editor that restarts or is reconfigured can cure.
void asyncTlsClientHandshake(
    std::shared_ptr<MaybeTlsStream> stream, const std::string& host,
    const TlsClientOptions& options,
    std::function<void(const std::string& error, const std::string& fingerprint, bool refused)>
        handler);

}  // namespace roomcast

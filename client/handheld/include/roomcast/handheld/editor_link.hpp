#pragma once
// EditorLink: the handheld's TCP connection to the editor, framed as proto/roomcast.proto says
// (4-byte big-endian length + Envelope, encoded and decoded by roomcast/common/framing.hpp).
// On every (re)connection it first pairs (PairRequest with the code, once) and/or
// authenticates (mutual HMAC challenge-response with the per-device token, see the proto
// header), then sends the HandheldHello; only then send() queues envelopes
// (MotionVector) with one write in flight and a small cap that drops the oldest for a slow
// editor (the freshest vector wins). It reads HandheldStatus (controlling / waiting),
// Error and ClockPing (answered with ClockPong) and logs status changes. When the editor is
// unreachable or goes away it retries with exponential backoff, logging once per outage;
// vectors produced meanwhile are dropped, not queued. A refusal (wrong code, not paired,
// revoked, an editor that cannot prove the token) is final: the link stops and failed()
// says why, since retrying would not help. With params.tls the connection is TLS
// (common/tls.hpp); a certificate that fails its check (a pin that differs, an untrusted
// chain, another name) and a TLS editor's ERROR_TLS_REQUIRED to a plain link are final too;
// other handshake failures (the editor restarting mid-handshake, no TLS from it yet) are
// retried like an outage. An editor that accepts but does not complete the handshake (TLS,
// pairing, authentication) within handshake_timeout_s is dropped and retried.
//
// Lifecycle: construct on an io_context, start(), send() from any thread, stop() from any
// thread (idempotent); the io_context's thread runs every handler. Not copyable.
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp uses std::exchange

#include <boost/asio.hpp>

#include "roomcast/common/framing.hpp"
#include "roomcast/common/tls.hpp"

namespace roomcast::handheld {

struct EditorLinkParams {
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  roomcast::v1::HandheldHello hello;
  double min_backoff_s = 0.2;
  double max_backoff_s = 5.0;
  std::size_t max_queued = 8;         // frames waiting behind the one in flight
  std::string token;                  // per-device token (raw bytes); empty = no authentication
  std::string pair_code;              // pair first with this 6-digit code (then `token` is set)
  TlsClientOptions tls;               // --tls / --tls-fingerprint
  double handshake_timeout_s = 10.0;  // connect to hello; 0 = no limit
};

class EditorLink : public std::enable_shared_from_this<EditorLink> {
 public:
  enum class State { Idle, Connecting, Connected, Stopped };

  EditorLink(boost::asio::io_context& io, EditorLinkParams params);
  EditorLink(const EditorLink&) = delete;
  EditorLink& operator=(const EditorLink&) = delete;

  void start();
  void stop();
  // Queues one envelope; returns false (dropped) when not connected.
  bool send(const roomcast::v1::Envelope& envelope);

  State state() const { return state_.load(); }
  roomcast::v1::HandheldStatus::State lastStatus() const { return status_.load(); }
  std::uint64_t framesSent() const { return sent_.load(); }
  std::uint64_t framesDropped() const { return dropped_.load(); }
  std::uint64_t connections() const { return connections_.load(); }
  // True when nothing is queued or being written (or the link is down).
  bool idle() const;

  // Final refusal ("" while none): the link has stopped.
  std::string failed() const;

  std::function<void(const roomcast::v1::HandheldStatus&)> on_status;  // set before start()
  // Pairing succeeded: store the token (called on the io thread; set before start()).
  std::function<void(const std::string& token)> on_paired;

 private:
  void connect();
  void scheduleReconnect();
  void startSession(std::shared_ptr<MaybeTlsStream> stream);  // TCP (and TLS) done
  void onConnected();
  void disconnect(const std::string& why);
  void enqueue(std::string frame, bool front);
  void writeNext();
  void readMore();
  void handle(const roomcast::v1::Envelope& env);
  void sendAuthStart();
  void sendHello();
  void fail(const std::string& why);

  boost::asio::io_context& io_;
  EditorLinkParams params_;
  boost::asio::ip::tcp::resolver resolver_;
  std::shared_ptr<boost::asio::ssl::context> tls_context_;  // with params_.tls.enabled
  std::shared_ptr<MaybeTlsStream> stream_;  // of the current connection; io thread only
  boost::asio::steady_timer retry_timer_;
  boost::asio::steady_timer handshake_timer_;  // connect() to the hello
  FrameDecoder decoder_;
  std::array<std::uint8_t, 4096> read_buf_{};
  std::deque<std::string> queue_;  // io thread only
  bool writing_ = false;           // io thread only
  // Bumped whenever a connection ends (io thread only): a read or write completing on the old
  // socket after that — a write that finished in the same poll as the editor's close — must
  // not touch the queue or the new connection.
  std::uint64_t generation_ = 0;
  double backoff_s_;
  bool outage_logged_ = false;
  std::atomic<State> state_{State::Idle};
  std::atomic<roomcast::v1::HandheldStatus::State> status_{
      roomcast::v1::HandheldStatus::STATE_UNSPECIFIED};
  std::atomic<std::uint64_t> sent_{0}, dropped_{0}, connections_{0};
  std::atomic<int> pending_{0};  // frames queued or in flight, for idle()
  enum class Phase { Pairing, Auth, Ready };
  Phase phase_ = Phase::Ready;      // io thread only
  std::string counter_nonce_;       // io thread only
  std::atomic<bool> ready_{false};  // the hello went out: vectors may follow
  mutable std::mutex fail_mutex_;
  std::string failed_;
};

}  // namespace roomcast::handheld

#pragma once
// EditorLink: the handheld's TCP connection to the editor, framed as proto/roomcast.proto says,
// carried by common's FramedConnection (the framing, the read loop, the write queue with one
// write in flight, the graceful close). On every (re)connection it first pairs (PairRequest
// with the code, once) and/or authenticates (mutual HMAC challenge-response with the
// per-device token, see the proto header), then sends the HandheldHello; only then send()
// queues envelopes (MotionVector), droppable, with a small cap that drops the oldest for a
// slow editor (the freshest vector wins). It reads HandheldStatus (controlling / waiting),
// Error and ClockPing (answered with ClockPong) and logs status changes. When the editor is
// unreachable or goes away it retries after common's Backoff, logging once per outage;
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
// thread (idempotent; it closes the connection gracefully: what is queued is flushed for at
// most a second). The io_context's thread runs every handler. Not copyable.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp uses std::exchange

#include <boost/asio.hpp>

#include "roomcast/common/backoff.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/common/tls.hpp"

namespace roomcast::handheld {

struct EditorLinkParams {
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  roomcast::v1::HandheldHello hello;
  // Reconnection delays: 0.2 s doubling up to 5 s, without jitter (one handheld per editor).
  Backoff::Params backoff{0.2, 5.0, 2.0, 0.0};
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
  // Over every connection (a closing one's once it has closed).
  std::uint64_t framesSent() const;
  std::uint64_t framesDropped() const;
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
  void startSession(MaybeTlsStream stream);  // TCP (and TLS) done
  void onMessage(std::uint64_t gen, const roomcast::v1::Envelope& env);
  void onClosed(std::uint64_t gen, const FramedConnection::Stats& stats, const std::string& reason);
  // Ends the current attempt or connection (closing it gracefully) and retries.
  void disconnect(const std::string& why);
  // Ends the current attempt or connection without retrying (stop(), fail()).
  void endConnection(const std::string& why);
  void sendControl(const roomcast::v1::Envelope& env);  // handshake and replies: not droppable
  void sendAuthStart();
  void sendHello();
  void fail(const std::string& why);
  std::shared_ptr<FramedConnection> connection() const;

  boost::asio::io_context& io_;
  EditorLinkParams params_;
  boost::asio::ip::tcp::resolver resolver_;
  std::shared_ptr<boost::asio::ssl::context> tls_context_;  // with params_.tls.enabled
  // The attempt in progress (io thread only): its socket while connecting, its stream during
  // the TLS handshake; closed when the attempt is given up.
  std::shared_ptr<boost::asio::ip::tcp::socket> connecting_;
  std::shared_ptr<MaybeTlsStream> handshaking_;
  boost::asio::steady_timer retry_timer_;
  boost::asio::steady_timer handshake_timer_;  // connect() to the hello
  // Bumped whenever an attempt or connection ends (io thread only): a completion or message
  // of the old one must not touch the new one.
  std::uint64_t generation_ = 0;
  Backoff backoff_;  // io thread only
  bool outage_logged_ = false;
  std::atomic<State> state_{State::Idle};
  std::atomic<roomcast::v1::HandheldStatus::State> status_{
      roomcast::v1::HandheldStatus::STATE_UNSPECIFIED};
  std::atomic<std::uint64_t> dropped_{0}, connections_{0};  // dropped_: not connected
  enum class Phase { Pairing, Auth, Ready };
  Phase phase_ = Phase::Ready;      // io thread only
  std::string counter_nonce_;       // io thread only
  std::atomic<bool> ready_{false};  // the hello went out: vectors may follow

  mutable std::mutex mutex_;  // guards conn_, closed_sent_, closed_dropped_, failed_
  std::shared_ptr<FramedConnection> conn_;
  std::uint64_t closed_sent_ = 0, closed_dropped_ = 0;  // of the connections that closed
  std::string failed_;
};

}  // namespace roomcast::handheld

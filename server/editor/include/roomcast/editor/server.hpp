#pragma once
// The editor's network side, laid out like the Asio examples (http/server, chat_server):
// Server owns the acceptor on editor.listen, the SIGINT/SIGTERM/SIGUSR1 handler (optional) and a
// periodic tick; every accepted socket becomes a Session (a FramedConnection: framing,
// bounded write queue, idle timeout, malformed or oversized input closes that connection
// only) registered with the SessionManager, which stops them all at shutdown. Sessions only
// move envelopes: the protocol is EditorCore's.
//
// Lifecycle: construct with an io_context, listen() binds (returns the error, e.g. address
// in use), start() begins accepting; stop() closes the acceptor and every session (from
// any thread: it posts to the io_context). With Options::tls every accepted socket first
// passes asyncTlsServerAccept (common/tls.hpp); a failure closes that socket only. All handlers run
// on the io_context, which the owner runs on one thread (the core is driven from there).
//
// Before authentication (from accept to the served hello) a connection is held to less: a
// ConnectionLimit slot (at most max_unauthenticated in total and
// max_unauthenticated_per_address from one address; a connection over either is closed at
// once and counted), messages of at most preauth_max_message_bytes (64 KiB: a hello or an
// auth message is small; raised to max_message_bytes when the hello is served), and
// handshake_timeout_s counted from accept, the TLS handshake included. A failed accept (no
// file descriptors left: EMFILE, ENFILE; no memory: ENOBUFS, ENOMEM) is retried after a delay
// of accept_backoff_min_s doubling to accept_backoff_max_s, one log line per episode,
// instead of at once (a busy loop that would starve the sessions that free descriptors).

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <system_error>
#include <utility>  // Boost 1.74 asio/awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include "roomcast/common/backoff.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/editor/connection_limit.hpp"
#include "roomcast/editor/editor_core.hpp"

namespace roomcast::editor {

class SessionManager;

class Session : public std::enable_shared_from_this<Session> {
 public:
  // `accepted`: when the socket was accepted (the handshake timeout counts from there);
  // `slot`: its place among the unauthenticated connections, given back at the hello;
  // `max_message_bytes`: the read limit once the hello is served.
  Session(PeerId id, std::shared_ptr<FramedConnection> connection, EditorCore& core,
          SessionManager& manager, EditorClock clock, EditorTime accepted,
          std::shared_ptr<ConnectionLimit::Slot> slot, std::size_t max_message_bytes);
  void start();
  void stop(const std::string& reason);
  PeerId id() const { return id_; }

 private:
  PeerId id_;
  std::shared_ptr<FramedConnection> connection_;
  EditorCore& core_;
  SessionManager& manager_;
  EditorClock clock_;  // the Server's
  EditorTime accepted_;
  std::shared_ptr<ConnectionLimit::Slot> slot_;
  std::size_t max_message_bytes_;
};

class SessionManager {
 public:
  void start(const std::shared_ptr<Session>& session);
  void erase(const std::shared_ptr<Session>& session);
  void stopAll(const std::string& reason);
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::set<std::shared_ptr<Session>> sessions_;
};

class Server {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    std::uint16_t port = 7700;  // 0: any free port (see port())
    std::size_t max_message_bytes = kDefaultMaxFrameBytes;
    std::size_t max_queue_bytes = 1u << 20;  // editor -> peer messages are small
    double idle_timeout_s = 10.0;
    double tick_s = 0.05;
    bool handle_signals = false;  // SIGINT/SIGTERM/SIGUSR1 call on_signal (the program sets it)
    // TLS for every connection (editor.tls); null = plain. A plain client then gets
    // Error{ERROR_TLS_REQUIRED} in plain and is closed; a TLS client of a plain server is
    // closed by its FramedConnection.
    std::shared_ptr<boost::asio::ssl::context> tls;
    double handshake_timeout_s = 5.0;  // accept to hello, the TLS handshake included
    EditorClock clock;                 // the time every core call gets (empty: EditorTime::now)
    // Before the hello (see the header comment).
    std::size_t max_unauthenticated = 64;
    std::size_t max_unauthenticated_per_address = 8;
    std::size_t preauth_max_message_bytes = 64u * 1024u;
    double accept_backoff_min_s = 0.01;
    double accept_backoff_max_s = 1.0;
  };
  // The connections before authentication and the accept loop, for /api/state and /metrics.
  struct ConnectionStats {
    ConnectionLimit::Stats limit;
    std::uint64_t accept_errors = 0;    // failed accepts
    std::uint64_t accept_backoffs = 0;  // episodes of failed accepts (each one log line)
  };
  static Options optionsFrom(const RoomConfig& room);

  Server(boost::asio::io_context& io, EditorCore& core, Options options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::error_code listen();
  void start();
  void stop();
  std::uint16_t port() const { return port_; }
  std::size_t sessions() const { return manager_.size(); }
  // Connections closed before a session: plain clients on TLS, failed TLS handshakes.
  std::uint64_t tlsRefused() const { return tls_refused_.load(); }
  ConnectionStats connectionStats() const;
  // Called on the io thread when SIGINT or SIGTERM (stop) or SIGUSR1 (open a pairing
  // window) arrives (handle_signals).
  std::function<void(int signal)> on_signal;

 private:
  void doSignal();
  void doAccept();
  void onAccepted(boost::asio::ip::tcp::socket socket);
  void onAcceptError(const boost::system::error_code& ec);
  void startSession(std::shared_ptr<FramedConnection> connection, EditorTime accepted,
                    std::shared_ptr<ConnectionLimit::Slot> slot);
  void doTick();

  boost::asio::io_context& io_;
  EditorCore& core_;
  Options options_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::signal_set signals_;
  boost::asio::steady_timer tick_timer_;
  boost::asio::steady_timer accept_timer_;  // the delay after a failed accept
  SessionManager manager_;
  std::shared_ptr<ConnectionLimit> limit_;
  Backoff accept_backoff_;             // io thread only
  std::uint64_t episode_errors_ = 0;   // io thread: failed accepts in this episode
  std::int64_t episode_start_us_ = 0;  // io thread: monotonic
  std::atomic<std::uint64_t> accept_errors_{0}, accept_backoffs_{0};
  PeerId next_id_ = 1;
  std::atomic<std::uint64_t> tls_refused_{0};
  std::uint16_t port_ = 0;
  bool stopped_ = false;
};

}  // namespace roomcast::editor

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

#include "roomcast/common/framed_connection.hpp"
#include "roomcast/editor/editor_core.hpp"

namespace roomcast::editor {

class SessionManager;

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(PeerId id, std::shared_ptr<FramedConnection> connection, EditorCore& core,
          SessionManager& manager, EditorClock clock);
  void start();
  void stop(const std::string& reason);
  PeerId id() const { return id_; }

 private:
  PeerId id_;
  std::shared_ptr<FramedConnection> connection_;
  EditorCore& core_;
  SessionManager& manager_;
  EditorClock clock_;  // the Server's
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
    double handshake_timeout_s = 5.0;  // bounds the TLS handshake (then the auth's own)
    EditorClock clock;                 // the time every core call gets (empty: EditorTime::now)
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
  // Called on the io thread when SIGINT or SIGTERM (stop) or SIGUSR1 (open a pairing
  // window) arrives (handle_signals).
  std::function<void(int signal)> on_signal;

 private:
  void doSignal();
  void doAccept();
  void startSession(std::shared_ptr<FramedConnection> connection);
  void doTick();

  boost::asio::io_context& io_;
  EditorCore& core_;
  Options options_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::signal_set signals_;
  boost::asio::steady_timer tick_timer_;
  SessionManager manager_;
  PeerId next_id_ = 1;
  std::atomic<std::uint64_t> tls_refused_{0};
  std::uint16_t port_ = 0;
  bool stopped_ = false;
};

}  // namespace roomcast::editor

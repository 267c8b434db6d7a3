#pragma once
// HttpSession and SessionManager (private to the HTTP output). A session reads requests
// with Beast's parser, asks the RequestHandler, and either writes the response (keep-alive:
// read the next request) or becomes an MJPEG stream / snapshot waiter fed by a FrameHub
// subscription. A stream keeps one write in flight and one pending frame (the freshest
// wins); a read stays posted to notice the viewer leaving. All handlers run on the
// session's strand and keep `self` alive; the hub listener runs on the publisher's thread
// and only swaps the pending slot and posts (it holds no strong reference, so the session
// is never destroyed on the publisher's thread). close() may be called several times and
// from the session's strand only; SessionManager::stopAll() posts it to every strand.
// With a TLS context the session first runs asyncTlsServerAccept (a plain-HTTP client gets a
// 400 naming https://, in plain) and then the same code over TLS: one stream type for both.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>  // Boost 1.74 asio with C++20 needs <utility> before it (std::exchange)

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "roomcast/common/tls.hpp"
#include "roomcast/http/frame_hub.hpp"
#include "roomcast/http/http_stats.hpp"
#include "roomcast/http/request_handler.hpp"

namespace roomcast::http {

class HttpSession;
class WebSocketSessions;
struct WebSocketOptions;

// The open sessions, and among them those not yet authenticated (no request of theirs has
// passed the access checks), per source address in accept order. The caps on the latter
// keep a slowloris from holding every place: when a new connection finds its address at
// `per_address`, its address's oldest unauthenticated connection makes room; when it finds
// `total` reached, the oldest of the address that holds the most does. So the newest always
// gets its chance (a dashboard sends its request within milliseconds and leaves the pool),
// and a lone client is not pushed out while another address holds more. Thread-safe.
struct SessionLimits {
  int total = 32;       // unauthenticated connections, all addresses; 0: no cap
  int per_address = 8;  // ... from one source address; 0: no cap
};

class SessionManager {
 public:
  using Limits = SessionLimits;
  // stats: borrowed, may be null (counts the unauthenticated connections).
  explicit SessionManager(HttpStats* stats = nullptr, Limits limits = {})
      : stats_(stats), limits_(limits) {}

  // Adds a new (unauthenticated) session from `address`; returns the session the caps close
  // to make room for it (null if none), already out of the pool: the caller closes it.
  std::shared_ptr<HttpSession> add(const std::shared_ptr<HttpSession>& session,
                                   const std::string& address);
  // The session's request passed the access checks: it leaves the unauthenticated pool.
  void authenticated(const HttpSession* session);
  void remove(const std::shared_ptr<HttpSession>& session);
  void stopAll();
  std::size_t size() const;
  std::size_t unauthenticated() const;

 private:
  bool leavePool(const HttpSession* session);  // with mutex_ held

  HttpStats* const stats_;
  const Limits limits_;
  mutable std::mutex mutex_;
  std::set<std::shared_ptr<HttpSession>> sessions_;
  struct Pending {
    std::uint64_t order;
    std::shared_ptr<HttpSession> session;
  };
  std::map<std::string, std::deque<Pending>> unauthenticated_;  // by source address
  std::size_t unauthenticated_count_ = 0;
  std::uint64_t next_order_ = 0;
};

struct SessionTimeouts {
  // From accept to the end of the first request that passes the access checks (TLS
  // handshake, header and body): a slowloris trickling bytes is closed when it runs out.
  std::chrono::milliseconds header{10000};
  std::chrono::milliseconds idle{30000};
  std::chrono::milliseconds write{20000};
  std::chrono::milliseconds snapshot{2000};
  // SO_SNDBUF of a streaming viewer's socket (0: the kernel's autotuning). Bounded, so a
  // slow viewer's backlog lives in our one-frame slot, where fresher frames replace it,
  // rather than in megabytes of kernel buffer that only add seconds of delay.
  int stream_send_buffer_bytes = 128 * 1024;
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  // tls: null for plain HTTP; else it must outlive the session. websockets: where an
  // upgraded /handheld/ws goes (null: upgrades are refused with 503); both borrowed.
  HttpSession(boost::asio::ip::tcp::socket socket, SessionManager& manager,
              const RequestHandler& handler, FrameHub& hub, std::shared_ptr<HttpStats> stats,
              SessionTimeouts timeouts, boost::asio::ssl::context* tls = nullptr,
              WebSocketSessions* websockets = nullptr,
              const WebSocketOptions* websocket_options = nullptr);
  ~HttpSession();
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  void start();
  void close();  // on the session's strand
  const std::string& peerAddress() const { return peer_address_; }
  boost::asio::any_io_executor executor() const { return executor_; }

 private:
  enum class Mode { Request, Stream, Snapshot, Closed };

  void doRead();
  void onRead(boost::beast::error_code ec);
  void sendReply(HttpReply reply);
  void onReplyWritten(boost::beast::error_code ec, std::size_t bytes);
  void startStream(HttpReply reply);
  void startSnapshot(HttpReply reply);
  // Hands the stream and the upgrade request to a WebSocketSession; this session ends
  // without touching the stream again.
  void startWebSocket();
  void watchForHangUp();
  // Called by the hub on the publisher's thread.
  void offer(const Frame& frame);
  void onFrameAvailable();
  void writePart(Frame frame);
  void onPartWritten(boost::beast::error_code ec, std::size_t bytes);

  using Stream = BasicMaybeTlsStream<boost::beast::tcp_stream>;
  static Stream makeStream(boost::asio::ip::tcp::socket socket, boost::asio::ssl::context* tls);

  Stream stream_;
  const boost::asio::any_io_executor executor_;
  SessionManager& manager_;
  const RequestHandler& handler_;
  FrameHub& hub_;
  std::shared_ptr<HttpStats> stats_;
  const SessionTimeouts timeouts_;
  WebSocketSessions* const websockets_;
  const WebSocketOptions* const websocket_options_;
  bool peer_loopback_ = false;
  std::string peer_;
  std::string peer_address_;
  std::string local_address_;
  int local_port_ = 0;
  bool authenticated_ = false;  // a request passed the access checks (out of the pool)
  std::chrono::steady_clock::time_point header_deadline_;  // accept + timeouts_.header

  Mode mode_ = Mode::Request;
  boost::beast::flat_buffer buffer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  int http_minor_ = 1;
  bool keep_alive_ = false;
  HttpReply reply_;  // the reply being written (owns body, jpeg, viewer place)
  std::string reply_head_;

  // Stream / snapshot state.
  std::string stream_name_;
  boost::asio::steady_timer timer_;  // write timeout (stream) or wait limit (snapshot)
  bool writing_ = false;
  Frame in_flight_;
  std::string part_head_;
  std::uint64_t last_sequence_ = 0;
  std::array<char, 512> discard_{};

  std::mutex slot_mutex_;
  std::optional<Frame> slot_;  // the freshest frame not yet written
  std::atomic<bool> notify_posted_{false};

  // Last member: destroyed first, so no listener call can see a half-destroyed session.
  std::unique_ptr<FrameHub::Subscription> subscription_;
};

}  // namespace roomcast::http

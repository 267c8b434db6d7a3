#pragma once
// WebSocketSession and WebSocketSessions (private to the HTTP output): the phone page's
// WebSocket on the HTTP port (/handheld/ws). An HttpSession whose request the RequestHandler
// answered with Kind::WebSocket hands its stream (plain or TLS) and the request over; the
// session accepts the upgrade with Beast, then every binary message (one serialized
// roomcast.v1.Envelope, no length prefix) goes to the owner's WebSocketHandler and the
// owner's messages come back through its WebSocketLink. Nothing here parses the messages:
// the editor decodes and validates them as it does the TCP handheld's.
//
// Limits: a message longer than max_message_bytes (64 KiB: a motion vector is ~40 bytes)
// closes the session with code 1009, a text message with 1003 (both counted); at most
// max_queue messages wait to be written (send() is false beyond); Beast's server timeouts
// (handshake, idle with pings). WebSocketSessions caps the open sessions (max_sessions in
// all, max_per_address from one address): a further upgrade is refused with 503 before the
// handshake. Threads: every handler runs on the stream's strand; send() and close() may be
// called from any thread (they post); the handler's callbacks run on the strand.
#include <chrono>
#include <cstddef>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>  // before Asio: Boost 1.74 awaitable.hpp uses std::exchange

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include "roomcast/common/tls.hpp"
#include "roomcast/http/http_stats.hpp"
#include "roomcast/http/request_handler.hpp"

namespace roomcast {
// Beast's websocket closes its next layer through these (found by argument-dependent
// lookup): the TLS stream's close_notify, or the TCP stream's shutdown.
template <class NextLayer>
void teardown(boost::beast::role_type role, BasicMaybeTlsStream<NextLayer>& stream,
              boost::system::error_code& ec) {
  if (stream.tls())
    boost::beast::teardown(role, *stream.tls(), ec);
  else
    boost::beast::teardown(role, stream.next(), ec);
}
template <class NextLayer, class Handler>
void async_teardown(boost::beast::role_type role, BasicMaybeTlsStream<NextLayer>& stream,
                    Handler&& handler) {
  if (stream.tls())
    boost::beast::async_teardown(role, *stream.tls(), std::forward<Handler>(handler));
  else
    boost::beast::async_teardown(role, stream.next(), std::forward<Handler>(handler));
}
template <class NextLayer>
void beast_close_socket(BasicMaybeTlsStream<NextLayer>& stream) {
  boost::system::error_code ec;
  stream.socket().close(ec);
}
}  // namespace roomcast

namespace roomcast::http {

class WebSocketSession;

class WebSocketSessions {
 public:
  struct Limits {
    int max_sessions = 16;    // open WebSocket sessions, all addresses
    int max_per_address = 4;  // ... from one source address
  };
  explicit WebSocketSessions(Limits limits) : limits_(limits) {}
  // A place for a session from `address`; false when a cap is reached.
  bool add(const std::shared_ptr<WebSocketSession>& session, const std::string& address);
  void remove(const WebSocketSession* session);
  void stopAll();
  std::size_t size() const;

 private:
  const Limits limits_;
  mutable std::mutex mutex_;
  std::map<const WebSocketSession*, std::pair<std::shared_ptr<WebSocketSession>, std::string>>
      sessions_;
  std::map<std::string, int> per_address_;
};

struct WebSocketOptions {
  std::size_t max_message_bytes = 64 * 1024;
  std::size_t max_queue = 64;
  std::chrono::milliseconds handshake{10000};
  std::chrono::milliseconds idle{30000};  // no byte this long: a ping, then closed
};

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  using Stream = BasicMaybeTlsStream<boost::beast::tcp_stream>;
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

  WebSocketSession(Stream stream, std::string peer, std::string address,
                   WebSocketSessions& registry, std::shared_ptr<HttpStats> stats,
                   WebSocketOptions options);
  WebSocketSession(const WebSocketSession&) = delete;
  WebSocketSession& operator=(const WebSocketSession&) = delete;

  // Accepts the upgrade `request`, then asks `open` for the handler of its messages.
  void start(Request request, HttpCallbacks::WebSocketOpen open);
  bool send(std::string message);         // any thread
  void close(const std::string& reason);  // any thread: the close handshake, then the socket
  void abort();                           // any thread: the socket at once (the server stops)
  const std::string& peer() const { return peer_; }

 private:
  void doRead();
  void onRead(boost::beast::error_code ec);
  void doWrite();
  void doClose();
  void finish(const std::string& reason);

  boost::beast::websocket::stream<Stream> ws_;
  const boost::asio::any_io_executor executor_;
  const std::string peer_;
  const std::string address_;
  WebSocketSessions& registry_;
  std::shared_ptr<HttpStats> stats_;
  const WebSocketOptions options_;
  WebSocketHandler handler_;
  boost::beast::flat_buffer buffer_;
  bool open_ = false;      // strand: the upgrade was accepted
  bool finished_ = false;  // strand: on_close was called
  bool writing_ = false;   // strand
  bool closing_ = false;   // strand: a close was sent or is due after the write
  std::string close_reason_;

  std::mutex queue_mutex_;
  std::deque<std::string> queue_;
  bool queue_closed_ = false;
};

}  // namespace roomcast::http

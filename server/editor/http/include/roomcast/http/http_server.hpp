#pragma once
// HttpServer: the editor's HTTP output (Boost.Beast on Asio, laid out like the Asio HTTP
// server example): an acceptor on editor.http, one session per connection (request/
// response with keep-alive, or a long-lived MJPEG stream fed from the FrameHub), a session
// manager that closes them all, and the RequestHandler that holds the protocol logic. The
// server runs its own io_context on its own thread(s) so that viewers never delay the
// editor's ingest; a slow viewer only ever holds the frame it is writing and the freshest
// one waiting (see FrameHub). Connections beyond max_viewers + 64 are closed at once;
// connections that have not yet passed the access checks are capped in total and per source
// address (the oldest makes room, see SessionManager) and closed header_timeout_s after
// accept if no request of theirs passed by then (slowloris).
//
// Lifecycle: construct (stores options), start() binds and starts the threads (returns the
// error, e.g. address in use, for the caller to log), stop() closes everything and joins;
// safe to call twice; the destructor calls stop(). start()/stop() from one thread; stats(),
// port() from any thread. The FrameHub must outlive the server.

#include <cstddef>
#include <memory>
#include <utility>  // before Asio: Boost 1.74 awaitable.hpp uses std::exchange

#include <boost/asio/ssl/context.hpp>

#include <string>
#include <system_error>
#include <vector>

#include "roomcast/common/room_config.hpp"
#include "roomcast/http/frame_hub.hpp"
#include "roomcast/http/http_stats.hpp"
#include "roomcast/http/request_handler.hpp"

namespace roomcast::http {

class HttpServer {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    int port = 8080;  // 0: any free port (see port())
    int threads = 1;
    int max_viewers = 64;          // MJPEG viewers, all streams together; then 503
    int max_connections = 0;       // 0: max_viewers + 64
    double idle_timeout_s = 30.0;  // a keep-alive connection silent this long is closed
    // From accept to the first request that passes the access checks (TLS handshake and
    // request included); not yet authenticated connections: at most this many in all and
    // from one source address (0: no cap).
    double header_timeout_s = 10.0;
    int max_unauthenticated = 32;
    int max_unauthenticated_per_address = 8;
    double write_timeout_s = 20.0;    // a viewer that accepts no byte of a part this long
    double snapshot_timeout_s = 2.0;  // wait for a fresh frame at most this long, then 503
    int stream_send_buffer_bytes = 128 * 1024;  // per MJPEG viewer socket; 0: kernel default
    // The phone page's WebSocket sessions (/handheld/ws): at most this many open, from one
    // address, and the longest message (an Envelope; a motion vector is ~40 bytes).
    int max_websockets = 16;
    int max_websockets_per_address = 4;
    std::size_t websocket_max_message_bytes = 64 * 1024;
    RequestHandler::Options handler;
    // HTTPS (editor.tls with http: true); null = plain HTTP. Shared with the editor's port.
    std::shared_ptr<boost::asio::ssl::context> tls;
  };
  // editor.http_host/http_port, output.max_viewers, the camera ids, the room name, the
  // allowed Host names (the listen address, the loopback names on a loopback listener,
  // editor.http_hosts), HTTPS with editor.tls, and the token (editor.http_token_file, read
  // here; throws std::runtime_error naming the file).
  static Options optionsFrom(const RoomConfig& room);

  HttpServer(Options options, FrameHub& hub, HttpCallbacks callbacks);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  std::error_code start();
  void stop();
  bool running() const;

  int port() const;  // the bound port (useful with port 0); 0 before start()
  const std::string& host() const;
  // The URL that opens the dashboard: "http://127.0.0.1:8080/", with "?token=..." when a
  // token is configured (the page then sets the cookie its requests carry).
  std::string dashboardUrl() const;
  std::shared_ptr<HttpStats> stats() const;
  const RequestHandler& handler() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace roomcast::http

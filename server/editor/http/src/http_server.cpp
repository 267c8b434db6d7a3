#include "roomcast/http/http_server.hpp"

#include "roomcast/common/auth.hpp"

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>

#include "http_session.hpp"
#include "websocket_session.hpp"

namespace roomcast::http {

namespace net = boost::asio;
using tcp = boost::asio::ip::tcp;

namespace {

std::chrono::milliseconds toMs(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

std::string readToken(const std::string& path, const std::string& where) {
  try {
    // A token file others may read is no secret: refused like the room secret.
    return readSecretFile(path, 8);
  } catch (const std::exception& e) {
    throw std::runtime_error((where.empty() ? std::string() : where + ": ") + e.what());
  }
}

// The handler's options, with the scheme an Origin must name from the server's TLS.
RequestHandler::Options handlerOptions(const HttpServer::Options& options) {
  RequestHandler::Options o = options.handler;
  o.https = options.tls != nullptr;
  return o;
}

}  // namespace

struct HttpServer::Impl {
  Impl(Options o, FrameHub& h, HttpCallbacks callbacks)
      : options(std::move(o)),
        hub(h),
        stats(std::make_shared<HttpStats>(options.max_viewers)),
        handler(handlerOptions(options), hub, stats, std::move(callbacks)),
        io(std::max(1, options.threads)),
        acceptor(io),
        manager(stats.get(),
                {options.max_unauthenticated, options.max_unauthenticated_per_address}),
        websockets({options.max_websockets, options.max_websockets_per_address}) {
    websocket_options.max_message_bytes = options.websocket_max_message_bytes;
  }

  void doAccept() {
    acceptor.async_accept(
        net::make_strand(io), [this](boost::system::error_code ec, tcp::socket socket) {
          if (ec) {
            if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
            spdlog::warn("HTTP accept on {}:{} failed: {}; accepting the next", options.host,
                         bound_port, ec.message());
          } else {
            const int max_connections =
                options.max_connections > 0 ? options.max_connections : options.max_viewers + 64;
            if (static_cast<int>(manager.size()) >= max_connections) {
              // Beyond the cap a connection costs only the accept: close it at once.
              stats->countRejectedConnection();
              boost::system::error_code ignored;
              socket.close(ignored);
            } else {
              SessionTimeouts timeouts;
              timeouts.header = toMs(options.header_timeout_s);
              timeouts.idle = toMs(options.idle_timeout_s);
              timeouts.write = toMs(options.write_timeout_s);
              timeouts.snapshot = toMs(options.snapshot_timeout_s);
              timeouts.stream_send_buffer_bytes = options.stream_send_buffer_bytes;
              auto session = std::make_shared<HttpSession>(std::move(socket), manager, handler, hub,
                                                           stats, timeouts, options.tls.get(),
                                                           &websockets, &websocket_options);
              if (auto victim = manager.add(session, session->peerAddress())) {
                // The caps on not yet authenticated connections: the oldest makes room.
                stats->countUnauthenticatedEvicted();
                logEviction(victim->peerAddress());
                net::post(victim->executor(), [victim] { victim->close(); });
              }
              session->start();
            }
          }
          doAccept();
        });
  }

  // One warning a minute at most while the caps close connections (an attack lasts).
  void logEviction(const std::string& address) {
    ++evicted_since_log;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_eviction_log < std::chrono::seconds(60)) return;
    spdlog::warn(
        "HTTP {}:{}: {} connection(s) without an authenticated request closed to make room "
        "since the last such line (caps: {} in all, {} per address; the latest for one from "
        "{}); the next such line in a minute at the earliest",
        options.host, bound_port, evicted_since_log, options.max_unauthenticated,
        options.max_unauthenticated_per_address, address);
    evicted_since_log = 0;
    last_eviction_log = now;
  }

  Options options;
  FrameHub& hub;
  std::shared_ptr<HttpStats> stats;
  RequestHandler handler;
  net::io_context io;
  tcp::acceptor acceptor;
  SessionManager manager;
  WebSocketSessions websockets;
  WebSocketOptions websocket_options;
  std::vector<std::thread> threads;
  int bound_port = 0;
  bool running = false;
  std::uint64_t evicted_since_log = 0;
  std::chrono::steady_clock::time_point last_eviction_log{};
};

HttpServer::Options HttpServer::optionsFrom(const RoomConfig& room) {
  Options options;
  options.host = room.editor.http_host;
  options.port = room.editor.http_port;
  options.max_viewers = room.output.max_viewers;
  options.idle_timeout_s = std::max(room.editor.idle_timeout_s, 30.0);
  options.handler.room_name = room.name;
  for (const auto& camera : room.cameras) options.handler.camera_ids.push_back(camera.id);
  if (!room.editor.http_token_file.empty()) {
    options.handler.token =
        readToken(room.editor.http_token_file, room.editor.http_token_file_where);
  } else if (!isLoopbackHost(room.editor.http_host)) {
    // The dashboard shows the pairing code and the streams show the room: not for anyone on
    // the network.
    throw std::runtime_error(room.file + ": editor.http " + room.editor.http_host +
                             " is not a loopback address: set editor.http_token_file (viewers "
                             "then add ?token= or Authorization: Bearer)");
  }
  options.handler.metrics_public = room.editor.metrics_public;
  // The names a browser may use for this server (DNS-rebinding defence): the listen address
  // unless it is a wildcard, the loopback names on loopback, editor.http_hosts.
  if (room.editor.http_host != "0.0.0.0" && room.editor.http_host != "::")
    options.handler.allowed_hosts.push_back(room.editor.http_host);
  if (isLoopbackHost(room.editor.http_host))
    for (const char* name : {"localhost", "127.0.0.1", "::1"})
      options.handler.allowed_hosts.emplace_back(name);
  for (const auto& name : room.editor.http_hosts) options.handler.allowed_hosts.push_back(name);
  return options;
}

HttpServer::HttpServer(Options options, FrameHub& hub, HttpCallbacks callbacks)
    : impl_(std::make_unique<Impl>(std::move(options), hub, std::move(callbacks))) {}

HttpServer::~HttpServer() {
  stop();
}

std::error_code HttpServer::start() {
  if (impl_->running) return {};
  boost::system::error_code ec;
  const auto address = net::ip::make_address(impl_->options.host, ec);
  if (ec) return std::make_error_code(std::errc::invalid_argument);
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(impl_->options.port));
  auto& acceptor = impl_->acceptor;
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    boost::system::error_code ignored;
    acceptor.close(ignored);
    return std::error_code(ec.value(), std::system_category());
  }
  impl_->bound_port = acceptor.local_endpoint().port();
  impl_->running = true;
  impl_->doAccept();
  for (int i = 0; i < std::max(1, impl_->options.threads); ++i) {
    impl_->threads.emplace_back([this] { impl_->io.run(); });
  }
  return {};
}

void HttpServer::stop() {
  if (!impl_->running) return;
  impl_->running = false;
  net::post(impl_->io, [impl = impl_.get()] {
    boost::system::error_code ignored;
    impl->acceptor.close(ignored);
    impl->manager.stopAll();
    impl->websockets.stopAll();
  });
  // Every session ends once its socket is closed; the threads return when no work is left.
  for (auto& thread : impl_->threads) thread.join();
  impl_->threads.clear();
}

bool HttpServer::running() const {
  return impl_->running;
}
int HttpServer::port() const {
  return impl_->bound_port;
}
const std::string& HttpServer::host() const {
  return impl_->options.host;
}
std::string HttpServer::dashboardUrl() const {
  const std::string& host = impl_->options.host;
  const bool v6 = host.find(':') != std::string::npos;
  std::string url = std::string(impl_->options.tls ? "https" : "http") + "://" +
                    (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port()) + "/";
  if (!impl_->options.handler.token.empty()) url += "?token=" + impl_->options.handler.token;
  return url;
}
std::shared_ptr<HttpStats> HttpServer::stats() const {
  return impl_->stats;
}
const RequestHandler& HttpServer::handler() const {
  return impl_->handler;
}

}  // namespace roomcast::http

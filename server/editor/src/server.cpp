#include "roomcast/editor/server.hpp"

#include <chrono>

#include <spdlog/spdlog.h>

namespace roomcast::editor {

namespace asio = boost::asio;
using boost::system::error_code;

Session::Session(PeerId id, std::shared_ptr<FramedConnection> connection, EditorCore& core,
                 SessionManager& manager, EditorClock clock)
    : id_(id),
      connection_(std::move(connection)),
      core_(core),
      manager_(manager),
      clock_(std::move(clock)) {}

void Session::start() {
  std::weak_ptr<FramedConnection> weak = connection_;
  PeerLink link;
  link.send = [weak](const v1::Envelope& env, bool droppable) {
    auto c = weak.lock();
    return c && c->send(env, droppable);
  };
  link.close = [weak](const std::string& reason) {
    if (auto c = weak.lock()) c->close(reason);
  };
  link.bytes_in = [weak]() -> std::uint64_t {
    auto c = weak.lock();
    return c ? c->stats().bytes_in : 0;
  };
  link.channel_binding = connection_->channelBinding();
  core_.onConnect(id_, std::move(link), connection_->peer(), clock_());
  auto self = shared_from_this();
  connection_->start([this, self](const v1::Envelope& env) { core_.onMessage(id_, env, clock_()); },
                     [this, self](const std::string& reason) {
                       core_.onClose(id_, reason, clock_());
                       manager_.erase(self);
                     });
}

void Session::stop(const std::string& reason) {
  connection_->close(reason);
}

void SessionManager::start(const std::shared_ptr<Session>& session) {
  {
    std::lock_guard lock(mutex_);
    sessions_.insert(session);
  }
  session->start();
}

void SessionManager::erase(const std::shared_ptr<Session>& session) {
  std::lock_guard lock(mutex_);
  sessions_.erase(session);
}

void SessionManager::stopAll(const std::string& reason) {
  std::set<std::shared_ptr<Session>> all;
  {
    std::lock_guard lock(mutex_);
    all = sessions_;
  }
  for (const auto& s : all) s->stop(reason);
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

Server::Options Server::optionsFrom(const RoomConfig& room) {
  Options o;
  o.host = room.editor.listen_host;
  o.port = static_cast<std::uint16_t>(room.editor.listen_port);
  o.max_message_bytes = room.editor.max_message_bytes;
  o.idle_timeout_s = room.editor.idle_timeout_s;
  o.handshake_timeout_s = room.editor.handshake_timeout_s;
  return o;
}

Server::Server(asio::io_context& io, EditorCore& core, Options options)
    : io_(io),
      core_(core),
      options_(std::move(options)),
      acceptor_(io),
      signals_(io),
      tick_timer_(io) {
  if (!options_.clock) options_.clock = &EditorTime::now;
}

Server::~Server() {
  error_code ec;
  acceptor_.close(ec);
}

std::error_code Server::listen() {
  error_code ec;
  const auto address = asio::ip::make_address(options_.host, ec);
  if (ec) return std::make_error_code(std::errc::invalid_argument);
  const asio::ip::tcp::endpoint endpoint(address, options_.port);
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::ip::tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    error_code ignored;
    acceptor_.close(ignored);
    return std::error_code(ec.value(), std::generic_category());
  }
  port_ = acceptor_.local_endpoint(ec).port();
  return {};
}

void Server::start() {
  if (options_.handle_signals) {
    signals_.add(SIGINT);
    signals_.add(SIGTERM);
    signals_.async_wait([this](const error_code& ec, int sig) {
      if (ec) return;
      spdlog::info("Signal {} received: stopping", sig);
      if (on_signal) on_signal(sig);
    });
  }
  doAccept();
  doTick();
}

void Server::doAccept() {
  acceptor_.async_accept([this](const error_code& ec, asio::ip::tcp::socket socket) {
    if (!acceptor_.is_open() || stopped_) return;
    if (ec) {
      if (ec != asio::error::operation_aborted)
        spdlog::warn("Accept on {}:{} failed: {}; accepting again", options_.host, port_,
                     ec.message());
    } else {
      FramedConnection::Options opts;
      opts.max_message_bytes = options_.max_message_bytes;
      opts.max_queue_bytes = options_.max_queue_bytes;
      opts.idle_timeout =
          std::chrono::milliseconds(static_cast<long>(options_.idle_timeout_s * 1000));
      if (!options_.tls) {
        startSession(std::make_shared<FramedConnection>(std::move(socket), opts));
      } else {
        error_code pec;
        const auto ep = socket.remote_endpoint(pec);
        const std::string peer =
            pec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
        auto stream = std::make_shared<MaybeTlsStream>(std::move(socket), *options_.tls);
        v1::Envelope refusal;
        refusal.mutable_error()->set_code(v1::Error::ERROR_TLS_REQUIRED);
        refusal.mutable_error()->set_message(
            "this editor requires TLS: start the client with --tls --tls-fingerprint FP (the "
            "fingerprint is in the editor's log and on its dashboard)");
        asyncTlsServerAccept(
            stream,
            std::chrono::milliseconds(static_cast<long>(options_.handshake_timeout_s * 1000)),
            encodeFrame(refusal), [this, stream, opts, peer](const std::string& error) {
              if (stopped_) return;
              if (!error.empty()) {
                ++tls_refused_;
                spdlog::warn("Connection from {} closed: {}; the other sessions go on", peer,
                             error);
                return;
              }
              startSession(std::make_shared<FramedConnection>(std::move(*stream), opts));
            });
      }
    }
    doAccept();
  });
}

void Server::startSession(std::shared_ptr<FramedConnection> connection) {
  manager_.start(std::make_shared<Session>(next_id_++, std::move(connection), core_, manager_,
                                           options_.clock));
}

void Server::doTick() {
  tick_timer_.expires_after(std::chrono::microseconds(static_cast<long>(options_.tick_s * 1e6)));
  tick_timer_.async_wait([this](const error_code& ec) {
    if (ec || stopped_) return;
    core_.tick(options_.clock());
    doTick();
  });
}

void Server::stop() {
  asio::post(io_, [this] {
    if (stopped_) return;
    stopped_ = true;
    error_code ec;
    acceptor_.close(ec);
    signals_.cancel(ec);
    tick_timer_.cancel();
    manager_.stopAll("editor shutting down");
  });
}

}  // namespace roomcast::editor

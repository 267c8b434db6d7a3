#include "roomcast/editor/server.hpp"

#include <algorithm>
#include <chrono>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"

namespace roomcast::editor {

namespace asio = boost::asio;
using boost::system::error_code;

Session::Session(PeerId id, std::shared_ptr<FramedConnection> connection, EditorCore& core,
                 SessionManager& manager, EditorClock clock, EditorTime accepted,
                 std::shared_ptr<ConnectionLimit::Slot> slot, std::size_t max_message_bytes)
    : id_(id),
      connection_(std::move(connection)),
      core_(core),
      manager_(manager),
      clock_(std::move(clock)),
      accepted_(accepted),
      slot_(std::move(slot)),
      max_message_bytes_(max_message_bytes) {}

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
  // Called by the core (on the io thread, inside this connection's message handler) when the
  // hello is served: the next frames may be as long as any, and the slot is free for another.
  link.admitted = [weak, slot = slot_, max = max_message_bytes_] {
    if (auto c = weak.lock()) c->setMaxReadBytes(max);
    if (slot) slot->release();
  };
  link.channel_binding = connection_->channelBinding();
  // The handshake timeout counts from accept, not from here (after a TLS handshake).
  core_.onConnect(id_, std::move(link), connection_->peer(), accepted_);
  auto self = shared_from_this();
  connection_->start([this, self](const v1::Envelope& env) { core_.onMessage(id_, env, clock_()); },
                     [this, self](const std::string& reason) {
                       if (slot_) slot_->release();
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
  o.max_unauthenticated = static_cast<std::size_t>(room.editor.max_unauthenticated_connections);
  o.max_unauthenticated_per_address =
      static_cast<std::size_t>(room.editor.max_unauthenticated_per_address);
  return o;
}

Server::Server(asio::io_context& io, EditorCore& core, Options options)
    : io_(io),
      core_(core),
      options_(std::move(options)),
      acceptor_(io),
      signals_(io),
      tick_timer_(io),
      accept_timer_(io),
      limit_(ConnectionLimit::create(
          {options_.max_unauthenticated, options_.max_unauthenticated_per_address})),
      accept_backoff_({options_.accept_backoff_min_s, options_.accept_backoff_max_s, 2.0, 0.0}) {
  if (!options_.clock) options_.clock = &EditorTime::now;
}

Server::ConnectionStats Server::connectionStats() const {
  return {limit_->stats(), accept_errors_.load(), accept_backoffs_.load()};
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
    signals_.add(SIGUSR1);
    doSignal();
  }
  doAccept();
  doTick();
}

void Server::doSignal() {
  signals_.async_wait([this](const error_code& ec, int sig) {
    if (ec) return;
    if (sig == SIGUSR1) {
      spdlog::info("Signal SIGUSR1 received: opening a pairing window");
      if (on_signal) on_signal(sig);
      return doSignal();
    }
    spdlog::info("Signal {} received: stopping", sig);
    if (on_signal) on_signal(sig);
  });
}

void Server::doAccept() {
  acceptor_.async_accept([this](const error_code& ec, asio::ip::tcp::socket socket) {
    if (!acceptor_.is_open() || stopped_) return;
    if (ec == asio::error::operation_aborted) return;
    if (ec) return onAcceptError(ec);
    if (episode_errors_ > 0) {
      spdlog::info("Accepting on {}:{} again after {} failed accepts in {:.1f} s", options_.host,
                   port_, episode_errors_, (monotonicUs() - episode_start_us_) / 1e6);
      episode_errors_ = 0;
      accept_backoff_.reset();
    }
    onAccepted(std::move(socket));
    doAccept();
  });
}

void Server::onAcceptError(const error_code& ec) {
  ++accept_errors_;
  // The client gave up between its connect and our accept: nothing is wrong here.
  if (ec == asio::error::connection_aborted) return doAccept();
  // Anything else (out of file descriptors or memory above all) would fail again at once:
  // accepting again immediately is a busy loop that keeps the io thread from the sessions
  // whose closing would free what is missing. Wait, doubling the delay, and say so once.
  const double delay_s = accept_backoff_.nextDelayS();
  if (episode_errors_++ == 0) {
    ++accept_backoffs_;
    episode_start_us_ = monotonicUs();
    spdlog::warn(
        "Accept on {}:{} failed: {}; accepting again in {:.0f} ms, backing off up to {:.1f} s "
        "({} sessions open)",
        options_.host, port_, ec.message(), delay_s * 1e3, options_.accept_backoff_max_s,
        manager_.size());
  }
  accept_timer_.expires_after(std::chrono::microseconds(static_cast<long>(delay_s * 1e6)));
  accept_timer_.async_wait([this](const error_code& tec) {
    if (tec || stopped_ || !acceptor_.is_open()) return;
    doAccept();
  });
}

void Server::onAccepted(asio::ip::tcp::socket socket) {
  const EditorTime accepted = options_.clock();  // the handshake timeout counts from here
  error_code pec;
  const auto ep = socket.remote_endpoint(pec);
  const std::string address = pec ? std::string("?") : ep.address().to_string();
  const std::string peer = pec ? address : address + ":" + std::to_string(ep.port());
  ConnectionLimit::Verdict verdict{};
  auto slot = limit_->admit(address, &verdict);
  if (!slot) {
    // Closed at once, before anything is allocated for it. Logged once per hundred.
    const auto st = limit_->stats();
    const std::uint64_t refused = st.refused_total + st.refused_per_address;
    if (refused % 100 == 1)
      spdlog::warn(
          "Refused connection from {}: {}; closed ({} refused so far, {} waiting to "
          "authenticate)",
          peer,
          verdict == ConnectionLimit::Verdict::OverAddress
              ? fmt::format("{} connections from that address wait to authenticate "
                            "(editor.max_unauthenticated_per_address)",
                            options_.max_unauthenticated_per_address)
              : fmt::format("{} connections wait to authenticate "
                            "(editor.max_unauthenticated_connections)",
                            options_.max_unauthenticated),
          refused, st.pending);
    error_code ignored;
    socket.close(ignored);
    return;
  }
  FramedConnection::Options opts;
  opts.max_message_bytes = options_.max_message_bytes;
  opts.max_read_bytes = std::min(options_.preauth_max_message_bytes, options_.max_message_bytes);
  opts.max_queue_bytes = options_.max_queue_bytes;
  opts.idle_timeout = std::chrono::milliseconds(static_cast<long>(options_.idle_timeout_s * 1000));
  if (!options_.tls) {
    startSession(std::make_shared<FramedConnection>(std::move(socket), opts), accepted,
                 std::move(slot));
    return;
  }
  auto stream = std::make_shared<MaybeTlsStream>(std::move(socket), *options_.tls);
  v1::Envelope refusal;
  refusal.mutable_error()->set_code(v1::Error::ERROR_TLS_REQUIRED);
  refusal.mutable_error()->set_message(
      "this editor requires TLS: start the client with --tls --tls-fingerprint FP (the "
      "fingerprint is in the editor's log and on its dashboard)");
  asyncTlsServerAccept(
      stream, std::chrono::milliseconds(static_cast<long>(options_.handshake_timeout_s * 1000)),
      encodeFrame(refusal),
      [this, stream, opts, peer, accepted, slot = std::move(slot)](const std::string& error) {
        if (stopped_) return;
        if (!error.empty()) {
          slot->release();
          ++tls_refused_;
          spdlog::warn("Connection from {} closed: {}; the other sessions go on", peer, error);
          return;
        }
        startSession(std::make_shared<FramedConnection>(std::move(*stream), opts), accepted, slot);
      });
}

void Server::startSession(std::shared_ptr<FramedConnection> connection, EditorTime accepted,
                          std::shared_ptr<ConnectionLimit::Slot> slot) {
  manager_.start(std::make_shared<Session>(next_id_++, std::move(connection), core_, manager_,
                                           options_.clock, accepted, std::move(slot),
                                           options_.max_message_bytes));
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
    accept_timer_.cancel();
    manager_.stopAll("editor shutting down");
  });
}

}  // namespace roomcast::editor

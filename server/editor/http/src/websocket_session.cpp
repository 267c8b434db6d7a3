#include "websocket_session.hpp"

#include <spdlog/spdlog.h>

namespace roomcast::http {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = boost::beast::websocket;

// ---- WebSocketSessions ------------------------------------------------------------------

bool WebSocketSessions::add(const std::shared_ptr<WebSocketSession>& session,
                            const std::string& address) {
  std::lock_guard lock(mutex_);
  if (limits_.max_sessions > 0 && static_cast<int>(sessions_.size()) >= limits_.max_sessions)
    return false;
  int& from_address = per_address_[address];
  if (limits_.max_per_address > 0 && from_address >= limits_.max_per_address) {
    if (from_address == 0) per_address_.erase(address);
    return false;
  }
  ++from_address;
  sessions_[session.get()] = {session, address};
  return true;
}

void WebSocketSessions::remove(const WebSocketSession* session) {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(session);
  if (it == sessions_.end()) return;
  if (--per_address_[it->second.second] <= 0) per_address_.erase(it->second.second);
  sessions_.erase(it);
}

void WebSocketSessions::stopAll() {
  std::vector<std::shared_ptr<WebSocketSession>> all;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [key, value] : sessions_) all.push_back(value.first);
  }
  for (const auto& s : all) s->abort();
}

std::size_t WebSocketSessions::size() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

// ---- WebSocketSession -------------------------------------------------------------------

WebSocketSession::WebSocketSession(Stream stream, std::string peer, std::string address,
                                   WebSocketSessions& registry, std::shared_ptr<HttpStats> stats,
                                   WebSocketOptions options)
    : ws_(std::move(stream)),
      executor_(ws_.get_executor()),
      peer_(std::move(peer)),
      address_(std::move(address)),
      registry_(registry),
      stats_(std::move(stats)),
      options_(options) {}

void WebSocketSession::start(Request request, HttpCallbacks::WebSocketOpen open) {
  // The TCP stream's own deadline (the HTTP header timeout) gives way to the websocket's.
  ws_.next_layer().next().expires_never();
  websocket::stream_base::timeout timeouts{};
  timeouts.handshake_timeout = options_.handshake;
  timeouts.idle_timeout = options_.idle;
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.read_message_max(options_.max_message_bytes);
  ws_.binary(true);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(beast::http::field::server, "roomcast");
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Referrer-Policy", "no-referrer");
  }));
  ws_.async_accept(
      request, [self = shared_from_this(), open = std::move(open)](beast::error_code ec) {
        if (ec) {
          spdlog::info("WebSocket upgrade from {} failed: {}; closed", self->peer_, ec.message());
          self->finish("upgrade failed: " + ec.message());
          return;
        }
        self->open_ = true;
        self->stats_->countWebSocket(+1);
        std::weak_ptr<WebSocketSession> weak = self;
        WebSocketLink link;
        link.send = [weak](std::string message) {
          auto s = weak.lock();
          return s && s->send(std::move(message));
        };
        link.close = [weak](const std::string& reason) {
          if (auto s = weak.lock()) s->close(reason);
        };
        self->handler_ = open(std::move(link), self->peer_);
        self->doRead();
      });
}

void WebSocketSession::doRead() {
  ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
    self->onRead(ec);
  });
}

void WebSocketSession::onRead(beast::error_code ec) {
  if (ec) {
    if (ec == websocket::error::message_too_big) {
      stats_->countWebSocketRefused("too_big");
      spdlog::warn("WebSocket {}: a message over {} bytes; closed", peer_,
                   options_.max_message_bytes);
      finish("message over " + std::to_string(options_.max_message_bytes) + " bytes");
      return;
    }
    finish(ec == websocket::error::closed ? "closed by the page" : ec.message());
    return;
  }
  if (!ws_.got_binary()) {
    // One binary message is one Envelope: text has no place in the protocol.
    stats_->countWebSocketRefused("text");
    spdlog::warn("WebSocket {}: a text message (only binary Envelopes are accepted); closed",
                 peer_);
    buffer_.consume(buffer_.size());
    close_reason_ = "text message";
    closing_ = true;
    if (!writing_) doClose();
    finish("a text message");
    return;
  }
  std::string message(static_cast<const char*>(buffer_.data().data()), buffer_.size());
  buffer_.consume(buffer_.size());
  if (handler_.on_message && !closing_) handler_.on_message(message);
  doRead();
}

bool WebSocketSession::send(std::string message) {
  {
    std::lock_guard lock(queue_mutex_);
    if (queue_closed_ || queue_.size() >= options_.max_queue) return false;
    queue_.push_back(std::move(message));
  }
  net::post(executor_, [self = shared_from_this()] {
    if (!self->writing_ && !self->closing_ && self->open_) self->doWrite();
  });
  return true;
}

void WebSocketSession::doWrite() {
  std::string* next = nullptr;
  {
    std::lock_guard lock(queue_mutex_);
    if (!queue_.empty()) next = &queue_.front();
  }
  if (!next) {
    if (closing_) doClose();
    return;
  }
  writing_ = true;
  ws_.async_write(net::buffer(*next),
                  [self = shared_from_this()](beast::error_code ec, std::size_t) {
                    self->writing_ = false;
                    {
                      std::lock_guard lock(self->queue_mutex_);
                      if (!self->queue_.empty()) self->queue_.pop_front();
                    }
                    if (ec) {
                      self->finish("write failed: " + ec.message());
                      return;
                    }
                    self->doWrite();
                  });
}

void WebSocketSession::close(const std::string& reason) {
  net::post(executor_, [self = shared_from_this(), reason] {
    if (self->closing_) return;
    self->closing_ = true;
    self->close_reason_ = reason;
    if (!self->open_) {
      beast::error_code ec;
      self->ws_.next_layer().socket().close(ec);
      return;
    }
    // Messages already queued (the editor's last Error) go first.
    if (!self->writing_) self->doWrite();
  });
}

void WebSocketSession::abort() {
  net::post(executor_, [self = shared_from_this()] {
    self->closing_ = true;
    beast::error_code ec;
    self->ws_.next_layer().socket().close(ec);
  });
}

void WebSocketSession::doClose() {
  {
    std::lock_guard lock(queue_mutex_);
    queue_closed_ = true;
    queue_.clear();
  }
  // A close reason is at most 123 bytes on the wire.
  websocket::close_reason why(websocket::close_code::policy_error, close_reason_.substr(0, 120));
  ws_.async_close(why, [self = shared_from_this()](beast::error_code) {
    beast::error_code ec;
    self->ws_.next_layer().socket().close(ec);
  });
}

void WebSocketSession::finish(const std::string& reason) {
  if (finished_) return;
  finished_ = true;
  {
    std::lock_guard lock(queue_mutex_);
    queue_closed_ = true;
  }
  if (open_) stats_->countWebSocket(-1);
  if (handler_.on_close) handler_.on_close(reason);
  handler_ = {};
  registry_.remove(this);
}

}  // namespace roomcast::http

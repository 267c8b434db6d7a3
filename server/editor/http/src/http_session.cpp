#include "http_session.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"
#include "roomcast/http/mjpeg.hpp"
#include "roomcast/http/request_reader.hpp"
#include "websocket_session.hpp"

namespace roomcast::http {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = boost::asio::ip::tcp;

// ---- SessionManager ---------------------------------------------------------------------

std::shared_ptr<HttpSession> SessionManager::add(const std::shared_ptr<HttpSession>& session,
                                                 const std::string& address) {
  std::lock_guard lock(mutex_);
  sessions_.insert(session);
  std::shared_ptr<HttpSession> victim;
  auto own = unauthenticated_.find(address);
  if (limits_.per_address > 0 && own != unauthenticated_.end() &&
      static_cast<int>(own->second.size()) >= limits_.per_address) {
    victim = own->second.front().session;
  } else if (limits_.total > 0 && static_cast<int>(unauthenticated_count_) >= limits_.total) {
    const std::deque<Pending>* most = nullptr;
    for (const auto& [addr, pending] : unauthenticated_) {
      if (pending.empty()) continue;
      if (!most || pending.size() > most->size() ||
          (pending.size() == most->size() && pending.front().order < most->front().order))
        most = &pending;
    }
    if (most) victim = most->front().session;
  }
  if (victim) leavePool(victim.get());
  unauthenticated_[address].push_back({next_order_++, session});
  ++unauthenticated_count_;
  if (stats_) stats_->countUnauthenticated(+1);
  return victim;
}

bool SessionManager::leavePool(const HttpSession* session) {
  const auto it = unauthenticated_.find(session->peerAddress());
  if (it == unauthenticated_.end()) return false;
  auto& pending = it->second;
  const auto found = std::find_if(pending.begin(), pending.end(),
                                  [&](const Pending& p) { return p.session.get() == session; });
  if (found == pending.end()) return false;
  pending.erase(found);
  if (pending.empty()) unauthenticated_.erase(it);
  --unauthenticated_count_;
  if (stats_) stats_->countUnauthenticated(-1);
  return true;
}

void SessionManager::authenticated(const HttpSession* session) {
  std::lock_guard lock(mutex_);
  leavePool(session);
}

void SessionManager::remove(const std::shared_ptr<HttpSession>& session) {
  std::lock_guard lock(mutex_);
  leavePool(session.get());
  sessions_.erase(session);
}

std::size_t SessionManager::unauthenticated() const {
  std::lock_guard lock(mutex_);
  return unauthenticated_count_;
}

void SessionManager::stopAll() {
  std::set<std::shared_ptr<HttpSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    sessions.swap(sessions_);
    if (stats_) stats_->countUnauthenticated(-static_cast<int>(unauthenticated_count_));
    unauthenticated_.clear();
    unauthenticated_count_ = 0;
  }
  for (const auto& session : sessions) {
    net::post(session->executor(), [session] { session->close(); });
  }
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

// ---- HttpSession ------------------------------------------------------------------------

HttpSession::Stream HttpSession::makeStream(tcp::socket socket, net::ssl::context* tls) {
  if (tls) return Stream(beast::tcp_stream(std::move(socket)), *tls);
  return Stream(beast::tcp_stream(std::move(socket)));
}

HttpSession::HttpSession(tcp::socket socket, SessionManager& manager, const RequestHandler& handler,
                         FrameHub& hub, std::shared_ptr<HttpStats> stats, SessionTimeouts timeouts,
                         net::ssl::context* tls, WebSocketSessions* websockets,
                         const WebSocketOptions* websocket_options)
    : stream_(makeStream(std::move(socket), tls)),
      executor_(stream_.get_executor()),
      manager_(manager),
      handler_(handler),
      hub_(hub),
      stats_(std::move(stats)),
      timeouts_(timeouts),
      websockets_(websockets),
      websocket_options_(websocket_options),
      header_deadline_(std::chrono::steady_clock::now() + timeouts.header),
      timer_(executor_) {
  const auto unmapped = [](net::ip::address address) {
    if (address.is_v6() && address.to_v6().is_v4_mapped())
      address = net::ip::make_address_v4(net::ip::v4_mapped, address.to_v6());
    return address;
  };
  beast::error_code ec;
  const auto endpoint = stream_.socket().remote_endpoint(ec);
  if (!ec) {
    const auto address = unmapped(endpoint.address());
    peer_loopback_ = address.is_loopback();
    peer_address_ = address.to_string();
    peer_ = peer_address_ + ":" + std::to_string(endpoint.port());
  }
  const auto local = stream_.socket().local_endpoint(ec);
  if (!ec) {
    local_address_ = unmapped(local.address()).to_string();
    local_port_ = local.port();
  }
  stats_->countConnection(+1);
}

HttpSession::~HttpSession() {
  subscription_.reset();
  stats_->countConnection(-1);
}

void HttpSession::start() {
  net::dispatch(executor_, [self = shared_from_this()] {
    if (!self->stream_.isTls()) return self->doRead();
    std::string host = "HOST";
    beast::error_code ec;
    if (const auto local = self->stream_.socket().local_endpoint(ec); !ec)
      host = (local.address().is_v6() ? "[" + local.address().to_string() + "]"
                                      : local.address().to_string()) +
             ":" + std::to_string(local.port());
    const std::string body = "This server speaks HTTPS: use https://" + host + "/\n";
    std::string reply =
        "HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain\r\nConnection: "
        "close\r\n" +
        securityHeaderLines() + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
        body;
    // The aliasing pointer keeps the session alive while the handshake runs; the handshake
    // is part of the header timeout counted from accept.
    asyncTlsServerAccept(std::shared_ptr<Stream>(self, &self->stream_), self->timeouts_.header,
                         std::move(reply), [self](const std::string& error) {
                           if (self->mode_ == Mode::Closed) return;
                           if (!error.empty()) {
                             spdlog::info("HTTPS connection from {} closed: {}", self->peer_,
                                          error);
                             self->close();
                             return;
                           }
                           self->doRead();
                         });
  });
}

void HttpSession::close() {
  if (mode_ == Mode::Closed) return;
  const Mode was = mode_;
  mode_ = Mode::Closed;
  // Unsubscribing waits for a listener call in progress (it only posts), then no more come.
  subscription_.reset();
  reply_.viewer.reset();
  timer_.cancel();
  beast::error_code ec;
  stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
  stream_.socket().close(ec);
  if (was == Mode::Stream) {
    spdlog::info("Viewer {} left stream '{}'; {} viewers remain", peer_, stream_name_,
                 stats_->viewers());
  }
  manager_.remove(shared_from_this());
}

void HttpSession::doRead() {
  if (mode_ == Mode::Closed) return;
  parser_.emplace();
  parser_->header_limit(8 * 1024);
  parser_->body_limit(64 * 1024);
  // Until a request passes the access checks, the deadline counted from accept holds,
  // however slowly the bytes come; then each request has the idle timeout.
  if (authenticated_)
    stream_.next().expires_after(timeouts_.idle);
  else
    stream_.next().expires_at(header_deadline_);
  bhttp::async_read(
      stream_, buffer_, *parser_,
      [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onRead(ec); });
}

void HttpSession::onRead(beast::error_code ec) {
  if (mode_ == Mode::Closed) return;
  if (ec) {
    // end_of_stream, timeout and operation_aborted are the normal ends of a connection.
    if (ec == bhttp::error::header_limit || ec == bhttp::error::body_limit) {
      HttpReply reply =
          textReply(ec == bhttp::error::header_limit ? 431 : 413, "request too large\n");
      keep_alive_ = false;
      sendReply(std::move(reply));
      return;
    }
    if (ec == bhttp::error::bad_method || ec == bhttp::error::bad_target ||
        ec == bhttp::error::bad_version || ec == bhttp::error::bad_field) {
      keep_alive_ = false;
      sendReply(textReply(400, "400 bad request\n"));
      return;
    }
    if (ec == beast::error::timeout && !authenticated_) {
      stats_->countHeaderTimeout();
      spdlog::debug("HTTP connection from {} sent no whole request within {} ms of accept; closed",
                    peer_, timeouts_.header.count());
    }
    close();
    return;
  }
  const auto& request = parser_->get();
  HttpRequest req = requestFrom(request);
  req.peer_loopback = peer_loopback_;
  req.peer = peer_;
  req.local_address = local_address_;
  req.local_port = local_port_;
  http_minor_ = request.version() == 10 ? 0 : 1;
  keep_alive_ = request.keep_alive();

  HttpReply reply = handler_.handle(req);
  if (!reply.authenticated) {
    keep_alive_ = false;  // a refused request (401, 421, 403, 400) closes the connection
  } else if (!authenticated_) {
    authenticated_ = true;
    manager_.authenticated(this);
  }
  switch (reply.kind) {
    case HttpReply::Kind::Response:
      sendReply(std::move(reply));
      break;
    case HttpReply::Kind::Stream:
      startStream(std::move(reply));
      break;
    case HttpReply::Kind::Snapshot:
      startSnapshot(std::move(reply));
      break;
    case HttpReply::Kind::WebSocket:
      startWebSocket();
      break;
  }
}

void HttpSession::startWebSocket() {
  const auto& open = handler_.callbacks().handheld_socket;
  auto session = websockets_ && open
                     ? std::make_shared<WebSocketSession>(
                           std::move(stream_), peer_, peer_address_, *websockets_, stats_,
                           websocket_options_ ? *websocket_options_ : WebSocketOptions{})
                     : nullptr;
  if (!session || !websockets_->add(session, peer_address_)) {
    if (session) {
      // Refused before the handshake: the stream is the WebSocketSession's now.
      stats_->countWebSocketRefused("cap");
      spdlog::warn("WebSocket from {} refused: too many open; closed", peer_);
      session->close("too many WebSocket sessions");
      mode_ = Mode::Closed;
      manager_.remove(shared_from_this());
      return;
    }
    keep_alive_ = false;
    sendReply(textReply(503, "503 no WebSocket here\n"));
    return;
  }
  // From here the stream belongs to the WebSocket session: this one only leaves.
  mode_ = Mode::Closed;
  subscription_.reset();
  manager_.remove(shared_from_this());
  session->start(parser_->release(), open);
}

void HttpSession::sendReply(HttpReply reply) {
  stats_->countRequest(reply.status);
  reply_ = std::move(reply);
  reply_head_ = responseHead(reply_, http_minor_, keep_alive_);
  std::array<net::const_buffer, 2> buffers{net::buffer(reply_head_), net::const_buffer()};
  if (!reply_.head) {
    buffers[1] = reply_.jpeg ? net::const_buffer(net::buffer(*reply_.jpeg))
                             : net::const_buffer(net::buffer(reply_.body));
  }
  stream_.next().expires_after(timeouts_.write);
  net::async_write(stream_, buffers,
                   [self = shared_from_this()](beast::error_code ec, std::size_t bytes) {
                     self->onReplyWritten(ec, bytes);
                   });
}

void HttpSession::onReplyWritten(beast::error_code ec, std::size_t bytes) {
  stats_->countBytes(bytes);
  reply_ = HttpReply();
  if (ec || !keep_alive_) {
    close();
    return;
  }
  mode_ = Mode::Request;
  doRead();
}

void HttpSession::startStream(HttpReply reply) {
  mode_ = Mode::Stream;
  stream_name_ = reply.stream;
  stats_->countRequest(200);
  reply_ = std::move(reply);       // holds the viewer place until close()
  stream_.next().expires_never();  // the stream's writes are timed by timer_
  beast::error_code ec;
  stream_.socket().set_option(tcp::no_delay(true), ec);
  if (timeouts_.stream_send_buffer_bytes > 0) {
    stream_.socket().set_option(
        net::socket_base::send_buffer_size(timeouts_.stream_send_buffer_bytes), ec);
  }
  spdlog::info("Viewer {} joined stream '{}' ({} of at most {} viewers)", peer_, stream_name_,
               stats_->viewers(), stats_->maxViewers());

  // The response head goes out as the first write; frames queue behind it in slot_.
  writing_ = true;
  reply_head_ = mjpegResponseHead();
  timer_.expires_after(timeouts_.write);
  timer_.async_wait([weak = weak_from_this()](beast::error_code tec) {
    if (auto self = weak.lock(); self && !tec && self->writing_) self->close();
  });
  net::async_write(stream_, net::buffer(reply_head_),
                   [self = shared_from_this()](beast::error_code wec, std::size_t bytes) {
                     self->onPartWritten(wec, bytes);
                   });

  subscription_ = hub_.subscribe(stream_name_, [this](const Frame& frame) { offer(frame); });
  // A viewer sees the latest frame at once if it is recent (a still programme stays
  // visible); duplicates of frames also delivered by the listener are skipped by sequence.
  if (auto latest = hub_.latest(stream_name_);
      latest && monotonicUs() - latest->publish_time_us < 1000000) {
    offer(*latest);
  }
  watchForHangUp();
}

void HttpSession::startSnapshot(HttpReply reply) {
  mode_ = Mode::Snapshot;
  stream_name_ = reply.stream;
  const bool head = reply.head;
  timer_.expires_after(timeouts_.snapshot);
  timer_.async_wait([weak = weak_from_this(), head](beast::error_code ec) {
    auto self = weak.lock();
    if (!self || ec || self->mode_ != Mode::Snapshot) return;
    self->subscription_.reset();
    self->mode_ = Mode::Request;
    self->sendReply(self->handler_.snapshotReply(std::nullopt, head));
  });
  reply_.head = head;
  subscription_ = hub_.subscribe(stream_name_, [this](const Frame& frame) { offer(frame); });
}

void HttpSession::watchForHangUp() {
  stream_.async_read_some(
      net::buffer(discard_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
        if (self->mode_ != Mode::Stream) return;
        if (ec) {
          self->close();  // the viewer hung up (or reset): free its place at once
          return;
        }
        self->watchForHangUp();
      });
}

void HttpSession::offer(const Frame& frame) {
  bool replaced = false;
  {
    std::lock_guard lock(slot_mutex_);
    replaced = slot_.has_value();
    slot_ = frame;
  }
  if (replaced) stats_->countFrameSkipped(stream_name_);
  if (!notify_posted_.exchange(true)) {
    net::post(executor_, [weak = weak_from_this()] {
      if (auto self = weak.lock()) self->onFrameAvailable();
    });
  }
}

void HttpSession::onFrameAvailable() {
  notify_posted_.store(false);
  if (mode_ == Mode::Snapshot) {
    std::optional<Frame> frame;
    {
      std::lock_guard lock(slot_mutex_);
      frame.swap(slot_);
    }
    if (!frame) return;
    subscription_.reset();
    timer_.cancel();
    mode_ = Mode::Request;
    const bool head = reply_.head;
    sendReply(handler_.snapshotReply(frame, head));
    return;
  }
  if (mode_ != Mode::Stream || writing_) return;
  std::optional<Frame> frame;
  {
    std::lock_guard lock(slot_mutex_);
    frame.swap(slot_);
  }
  if (frame) writePart(std::move(*frame));
}

void HttpSession::writePart(Frame frame) {
  if (frame.sequence <= last_sequence_) return;  // already sent (latest + listener race)
  last_sequence_ = frame.sequence;
  writing_ = true;
  in_flight_ = std::move(frame);
  part_head_ = mjpegPartHead(in_flight_);
  const std::array<net::const_buffer, 3> buffers{
      net::buffer(part_head_), net::buffer(*in_flight_.jpeg), net::buffer(kMjpegPartTail, 2)};
  timer_.expires_after(timeouts_.write);
  timer_.async_wait([weak = weak_from_this()](beast::error_code ec) {
    auto self = weak.lock();
    if (!self || ec || !self->writing_) return;
    spdlog::warn("Viewer {} of '{}' accepted nothing for {} ms; closing it", self->peer_,
                 self->stream_name_, self->timeouts_.write.count());
    self->close();
  });
  net::async_write(stream_, buffers,
                   [self = shared_from_this()](beast::error_code ec, std::size_t bytes) {
                     self->onPartWritten(ec, bytes);
                   });
}

void HttpSession::onPartWritten(beast::error_code ec, std::size_t bytes) {
  writing_ = false;
  timer_.cancel();
  stats_->countBytes(bytes);
  if (mode_ != Mode::Stream) return;
  if (ec) {
    close();
    return;
  }
  if (in_flight_.jpeg) {
    stats_->countFrameSent(stream_name_,
                           static_cast<double>(monotonicUs() - in_flight_.publish_time_us) * 1e-6);
    in_flight_ = Frame();
  }
  std::optional<Frame> frame;
  {
    std::lock_guard lock(slot_mutex_);
    frame.swap(slot_);
  }
  while (frame && frame->sequence <= last_sequence_) {
    std::lock_guard lock(slot_mutex_);
    frame.reset();
    frame.swap(slot_);
  }
  if (frame) writePart(std::move(*frame));
}

}  // namespace roomcast::http

#include "roomcast/handheld/editor_link.hpp"

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/protocol.hpp"

namespace roomcast::handheld {

namespace asio = boost::asio;
using asio::ip::tcp;
namespace v1 = roomcast::v1;

namespace {
const char* statusName(v1::HandheldStatus::State s) {
  switch (s) {
    case v1::HandheldStatus::STATE_CONTROLLING:
      return "controlling the pointer";
    case v1::HandheldStatus::STATE_WAITING:
      return "waiting (another handheld has the pointer)";
    case v1::HandheldStatus::STATE_REFUSED:
      return "refused";
    default:
      return "unspecified";
  }
}
}  // namespace

EditorLink::EditorLink(asio::io_context& io, EditorLinkParams params)
    : io_(io),
      params_(std::move(params)),
      resolver_(io),
      retry_timer_(io),
      handshake_timer_(io),
      backoff_(params_.backoff) {
  if (params_.tls.enabled) tls_context_ = makeTlsClientContext();
}

void EditorLink::start() {
  asio::post(io_, [self = shared_from_this()] {
    if (self->state_ == State::Idle) self->connect();
  });
}

void EditorLink::stop() {
  asio::post(io_, [self = shared_from_this()] {
    if (self->state_ == State::Stopped) return;
    self->state_ = State::Stopped;
    self->endConnection("the handheld stops");
  });
}

std::shared_ptr<FramedConnection> EditorLink::connection() const {
  std::lock_guard lock(mutex_);
  return conn_;
}

bool EditorLink::idle() const {
  if (state_ != State::Connected) return true;
  const auto c = connection();
  return !c || c->queuedBytes() == 0;
}

std::uint64_t EditorLink::framesSent() const {
  std::lock_guard lock(mutex_);
  return closed_sent_ + (conn_ ? conn_->stats().messages_out : 0);
}

std::uint64_t EditorLink::framesDropped() const {
  std::lock_guard lock(mutex_);
  std::uint64_t n = dropped_.load() + closed_dropped_;
  if (conn_) {
    const auto s = conn_->stats();
    n += s.dropped_out + s.unsent_at_close;
  }
  return n;
}

void EditorLink::connect() {
  if (state_ == State::Stopped) return;
  state_ = State::Connecting;
  const std::uint64_t gen = generation_;
  // From here to the hello: an editor that accepts and then says nothing (a TLS or
  // authentication handshake that never completes) must not hold the handheld forever.
  if (params_.handshake_timeout_s > 0) {
    handshake_timer_.expires_after(
        std::chrono::microseconds(static_cast<std::int64_t>(params_.handshake_timeout_s * 1e6)));
    handshake_timer_.async_wait(
        [self = shared_from_this(), gen](const boost::system::error_code& ec) {
          if (ec || gen != self->generation_ || self->state_ == State::Stopped || self->ready_)
            return;
          self->disconnect(fmt::format("no answer from the editor within {} s",
                                       self->params_.handshake_timeout_s));
        });
  }
  resolver_.async_resolve(
      params_.host, std::to_string(params_.port),
      [self = shared_from_this(), gen](const boost::system::error_code& ec,
                                       tcp::resolver::results_type results) {
        if (self->state_ == State::Stopped || gen != self->generation_) return;
        if (ec) {
          self->disconnect("cannot resolve " + self->params_.host + ": " + ec.message());
          return;
        }
        auto socket = std::make_shared<tcp::socket>(self->io_);
        self->connecting_ = socket;  // closed if the attempt is given up
        asio::async_connect(
            *socket, results,
            [self, socket, gen](const boost::system::error_code& ec2, const tcp::endpoint&) {
              if (self->state_ == State::Stopped || gen != self->generation_) return;
              self->connecting_.reset();
              if (ec2) {
                self->disconnect(ec2.message());
                return;
              }
              if (!self->tls_context_)
                return self->startSession(MaybeTlsStream(std::move(*socket)));
              auto stream =
                  std::make_shared<MaybeTlsStream>(std::move(*socket), *self->tls_context_);
              self->handshaking_ = stream;  // stop() closes it during the handshake
              asyncTlsClientHandshake(
                  stream, self->params_.host, self->params_.tls,
                  [self, stream, gen](const std::string& error, const std::string&, bool refused) {
                    if (self->state_ == State::Stopped || gen != self->generation_) return;
                    self->handshaking_.reset();
                    // A certificate that fails the pin, the CA store or the name stays so:
                    // retrying would not help. Anything else (an editor restarting
                    // mid-handshake, one not yet switched to TLS) is retried with backoff.
                    if (refused) return self->fail(error);
                    if (!error.empty()) return self->disconnect(error);
                    self->startSession(std::move(*stream));
                  });
            });
      });
}

void EditorLink::startSession(MaybeTlsStream stream) {
  FramedConnection::Options options;
  options.max_queue_messages = params_.max_queued + 1;  // the one in flight and the waiting
  auto conn = std::make_shared<FramedConnection>(std::move(stream), options);
  {
    std::lock_guard lock(mutex_);
    conn_ = conn;
  }
  state_ = State::Connected;
  ++connections_;
  backoff_.reset();
  outage_logged_ = false;
  ready_ = false;
  const std::uint64_t gen = generation_;
  const std::weak_ptr<EditorLink> weak = weak_from_this();
  // The close handler runs inside the connection (closing it), so the raw pointer is valid.
  conn->start(
      [weak, gen](const v1::Envelope& env) {
        if (auto self = weak.lock()) self->onMessage(gen, env);
      },
      [weak, gen, c = conn.get()](const std::string& reason) {
        if (auto self = weak.lock()) self->onClosed(gen, c->stats(), reason);
      });
  if (!params_.pair_code.empty()) {
    spdlog::info("connected to editor {}:{}{}; pairing device {} with code {}", params_.host,
                 params_.port, conn->isTls() ? " over TLS" : "", params_.hello.device_id(),
                 params_.pair_code);
    phase_ = Phase::Pairing;
    v1::Envelope env;
    auto* r = env.mutable_pair_request();
    r->set_device_id(params_.hello.device_id());
    r->set_name(params_.hello.name());
    r->set_code(params_.pair_code);
    r->set_protocol_version(kProtocolVersion);
    sendControl(env);
  } else if (!params_.token.empty()) {
    spdlog::debug("connected to editor {}:{}; authenticating device {}", params_.host, params_.port,
                  params_.hello.device_id());
    sendAuthStart();
  } else {
    sendHello();
  }
}

void EditorLink::sendControl(const v1::Envelope& env) {
  if (const auto c = connection()) c->send(env, false);
}

void EditorLink::sendAuthStart() {
  phase_ = Phase::Auth;
  counter_nonce_ = randomBytes(kAuthNonceBytes);
  v1::Envelope env;
  auto* a = env.mutable_auth_response();
  a->set_role("handheld");
  a->set_identity(params_.hello.device_id());
  a->set_counter_nonce(counter_nonce_);
  a->set_protocol_version(kProtocolVersion);
  sendControl(env);
}

void EditorLink::sendHello() {
  phase_ = Phase::Ready;
  const auto c = connection();
  const bool tls = c && c->isTls();
  spdlog::info("connected to editor {}:{}{}{}; sending hello (device {}, mode {}, {}x{} at {} fps)",
               params_.host, params_.port,
               !tls                              ? ""
               : params_.tls.fingerprint.empty() ? " over TLS (certificate trusted by the CA store)"
                                                 : " over TLS (certificate fingerprint pinned)",
               params_.token.empty() ? "" : ", authenticated", params_.hello.device_id(),
               params_.hello.mode(), params_.hello.width_px(), params_.hello.height_px(),
               params_.hello.fps());
  v1::Envelope env;
  *env.mutable_handheld_hello() = params_.hello;
  env.mutable_handheld_hello()->set_protocol_version(kProtocolVersion);
  sendControl(env);
  ready_ = true;
  handshake_timer_.cancel();
}

std::string EditorLink::failed() const {
  std::lock_guard lock(mutex_);
  return failed_;
}

void EditorLink::fail(const std::string& why) {
  {
    std::lock_guard lock(mutex_);
    failed_ = why;
  }
  spdlog::error("editor {}:{}: {}; stopping", params_.host, params_.port, why);
  state_ = State::Stopped;
  endConnection(why);
}

void EditorLink::endConnection(const std::string& why) {
  ++generation_;
  ready_ = false;
  retry_timer_.cancel();
  handshake_timer_.cancel();
  resolver_.cancel();
  boost::system::error_code ec;
  if (connecting_) connecting_->close(ec);
  connecting_.reset();
  if (handshaking_) handshaking_->socket().close(ec);
  handshaking_.reset();
  std::shared_ptr<FramedConnection> c;
  {
    std::lock_guard lock(mutex_);
    c = std::move(conn_);
    conn_.reset();
  }
  // Graceful: what is queued goes out, then FIN; its close handler (onClosed) counts it.
  if (c) c->close(why);
}

void EditorLink::onClosed(std::uint64_t gen, const FramedConnection::Stats& stats,
                          const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    closed_sent_ += stats.messages_out;
    closed_dropped_ += stats.dropped_out + stats.unsent_at_close;
    if (gen == generation_) conn_.reset();
  }
  if (gen != generation_ || state_ == State::Stopped) return;  // already ended by us
  disconnect(reason);
}

void EditorLink::disconnect(const std::string& why) {
  if (state_ == State::Stopped) return;
  const bool was_connected = state_ == State::Connected;
  endConnection(why);
  status_ = v1::HandheldStatus::STATE_UNSPECIFIED;
  if (was_connected) {
    spdlog::warn("editor {}:{} went away ({}); reconnecting", params_.host, params_.port, why);
    backoff_.reset();
  } else if (!outage_logged_) {
    spdlog::warn("editor {}:{} unreachable ({}); retrying with backoff up to {} s", params_.host,
                 params_.port, why, params_.backoff.max_s);
    outage_logged_ = true;
  }
  scheduleReconnect();
}

void EditorLink::scheduleReconnect() {
  state_ = State::Connecting;
  const double delay_s = backoff_.nextDelayS();
  retry_timer_.expires_after(std::chrono::microseconds(static_cast<std::int64_t>(delay_s * 1e6)));
  retry_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (ec || self->state_ == State::Stopped) return;  // operation_aborted: stopping
    self->connect();
  });
}

bool EditorLink::send(const v1::Envelope& envelope) {
  if (state_ != State::Connected || !ready_) {
    ++dropped_;
    return false;
  }
  const auto c = connection();
  if (!c || !c->send(envelope, true)) {  // droppable: the freshest vector wins
    ++dropped_;
    return false;
  }
  return true;
}

void EditorLink::onMessage(std::uint64_t gen, const v1::Envelope& env) {
  if (gen != generation_ || state_ == State::Stopped) return;  // a connection that ended
  if (env.has_handheld_status()) {
    const auto& st = env.handheld_status();
    if (st.state() != status_.load()) {
      spdlog::info("editor says: {}{}{} (injector {})", statusName(st.state()),
                   st.message().empty() ? "" : ": ", printable(st.message(), kLogMessageBytes),
                   st.injector().empty() ? "none" : printable(st.injector()));
    }
    status_ = st.state();
    if (on_status) on_status(st);
  } else if (env.has_pair_response()) {
    const auto& r = env.pair_response();
    if (phase_ != Phase::Pairing) return;
    if (!r.ok()) return fail("pairing refused: " + printable(r.message(), kLogMessageBytes));
    if (r.token().size() < kMinSecretBytes) return fail("pairing answered with a short token");
    params_.token = r.token();
    params_.pair_code.clear();  // a code pairs once; reconnections authenticate
    spdlog::info("paired with the editor ({}); authenticating", printable(r.message()));
    if (on_paired) on_paired(params_.token);
    sendAuthStart();
  } else if (env.has_auth_challenge()) {
    const auto& ch = env.auth_challenge();
    if (phase_ != Phase::Auth) return disconnect("AuthChallenge out of place");
    if (auto problem = protocolVersionProblem(ch.protocol_version(), "editor", "handheld");
        !problem.empty())
      return fail(problem);
    // The proofs cover this TLS session's channel binding ("" on plain TCP): a relay
    // between two TLS sessions cannot make the editor's.
    const auto c = connection();
    const std::string binding = c ? c->channelBinding() : std::string();
    if (ch.nonce().size() != kAuthNonceBytes ||
        !constantTimeEqual(ch.mac(), editorAuthMac(params_.token, params_.hello.device_id(),
                                                   counter_nonce_, ch.nonce(), binding)))
      return fail(binding.empty()
                      ? "the editor did not prove this handheld's token (another editor?)"
                      : "the editor did not prove this handheld's token on this TLS session "
                        "(another editor, or a relay between them?)");
    v1::Envelope env2;
    auto* a = env2.mutable_auth_response();
    a->set_role("handheld");
    a->set_identity(params_.hello.device_id());
    a->set_mac(clientAuthMac(params_.token, "handheld", params_.hello.device_id(), ch.nonce(),
                             counter_nonce_, binding));
    sendControl(env2);
    sendHello();
  } else if (env.has_error()) {
    const auto code = env.error().code();
    if (code == v1::Error::ERROR_AUTH || code == v1::Error::ERROR_RATE_LIMIT ||
        code == v1::Error::ERROR_TLS_REQUIRED || code == v1::Error::ERROR_PROTOCOL_VERSION)
      return fail("refused: " + printable(env.error().message(), kLogMessageBytes));
    spdlog::warn("editor reports error {}: {}", static_cast<int>(env.error().code()),
                 printable(env.error().message(), kLogMessageBytes));
  } else if (env.has_clock_ping()) {
    v1::Envelope pong;
    auto* p = pong.mutable_clock_pong();
    p->set_id(env.clock_ping().id());
    p->set_t0_us(env.clock_ping().t0_us());
    p->set_t1_us(wallTimeUs());
    p->set_t2_us(wallTimeUs());
    sendControl(pong);
  }
}

}  // namespace roomcast::handheld

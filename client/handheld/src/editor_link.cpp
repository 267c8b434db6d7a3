#include "roomcast/handheld/editor_link.hpp"

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"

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
      backoff_s_(params_.min_backoff_s) {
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
    ++self->generation_;
    boost::system::error_code ec;
    self->retry_timer_.cancel();
    self->handshake_timer_.cancel();
    self->resolver_.cancel();
    if (self->stream_) {
      self->stream_->socket().shutdown(tcp::socket::shutdown_both, ec);
      self->stream_->socket().close(ec);
    }
    self->pending_ -= static_cast<int>(self->queue_.size());
    self->queue_.clear();
  });
}

bool EditorLink::idle() const {
  return pending_.load() == 0 || state_ != State::Connected;
}

void EditorLink::connect() {
  if (state_ == State::Stopped) return;
  state_ = State::Connecting;
  // From here to the hello: an editor that accepts and then says nothing (a TLS or
  // authentication handshake that never completes) must not hold the handheld forever.
  if (params_.handshake_timeout_s > 0) {
    handshake_timer_.expires_after(
        std::chrono::microseconds(static_cast<std::int64_t>(params_.handshake_timeout_s * 1e6)));
    handshake_timer_.async_wait(
        [self = shared_from_this(), gen = generation_](const boost::system::error_code& ec) {
          if (ec || gen != self->generation_ || self->state_ == State::Stopped || self->ready_)
            return;
          self->disconnect(fmt::format("no answer from the editor within {} s",
                                       self->params_.handshake_timeout_s));
        });
  }
  resolver_.async_resolve(
      params_.host, std::to_string(params_.port),
      [self = shared_from_this()](const boost::system::error_code& ec,
                                  tcp::resolver::results_type results) {
        if (self->state_ == State::Stopped) return;
        if (ec) {
          self->disconnect("cannot resolve " + self->params_.host + ": " + ec.message());
          return;
        }
        auto socket = std::make_shared<tcp::socket>(self->io_);
        asio::async_connect(
            *socket, results,
            [self, socket](const boost::system::error_code& ec2, const tcp::endpoint&) {
              if (self->state_ == State::Stopped) return;
              if (ec2) {
                self->disconnect(ec2.message());
                return;
              }
              if (!self->tls_context_)
                return self->startSession(std::make_shared<MaybeTlsStream>(std::move(*socket)));
              auto stream =
                  std::make_shared<MaybeTlsStream>(std::move(*socket), *self->tls_context_);
              self->stream_ = stream;  // stop() closes it during the handshake
              asyncTlsClientHandshake(
                  stream, self->params_.host, self->params_.tls,
                  [self, stream, gen = self->generation_](const std::string& error,
                                                          const std::string&, bool refused) {
                    if (self->state_ == State::Stopped || gen != self->generation_) return;
                    // A certificate that fails the pin, the CA store or the
                    // name stays so: retrying would not help. Anything else
                    // (an editor restarting mid-handshake, one not yet
                    // switched to TLS) is retried with backoff.
                    if (refused) return self->fail(error);
                    if (!error.empty()) return self->disconnect(error);
                    self->startSession(stream);
                  });
            });
      });
}

void EditorLink::startSession(std::shared_ptr<MaybeTlsStream> stream) {
  stream_ = std::move(stream);
  onConnected();
}

void EditorLink::onConnected() {
  boost::system::error_code ec;
  stream_->socket().set_option(tcp::no_delay(true), ec);
  state_ = State::Connected;
  ++connections_;
  backoff_s_ = params_.min_backoff_s;
  outage_logged_ = false;
  decoder_ = FrameDecoder();
  ready_ = false;
  if (!params_.pair_code.empty()) {
    spdlog::info("connected to editor {}:{}{}; pairing device {} with code {}", params_.host,
                 params_.port, stream_->isTls() ? " over TLS" : "", params_.hello.device_id(),
                 params_.pair_code);
    phase_ = Phase::Pairing;
    v1::Envelope env;
    auto* r = env.mutable_pair_request();
    r->set_device_id(params_.hello.device_id());
    r->set_name(params_.hello.name());
    r->set_code(params_.pair_code);
    enqueue(encodeFrame(env), true);
  } else if (!params_.token.empty()) {
    spdlog::debug("connected to editor {}:{}; authenticating device {}", params_.host, params_.port,
                  params_.hello.device_id());
    sendAuthStart();
  } else {
    sendHello();
  }
  readMore();
}

void EditorLink::sendAuthStart() {
  phase_ = Phase::Auth;
  counter_nonce_ = randomBytes(kAuthNonceBytes);
  v1::Envelope env;
  auto* a = env.mutable_auth_response();
  a->set_role("handheld");
  a->set_identity(params_.hello.device_id());
  a->set_counter_nonce(counter_nonce_);
  ++pending_;
  enqueue(encodeFrame(env), false);
}

void EditorLink::sendHello() {
  phase_ = Phase::Ready;
  spdlog::info("connected to editor {}:{}{}{}; sending hello (device {}, mode {}, {}x{} at {} fps)",
               params_.host, params_.port,
               !stream_->isTls()                 ? ""
               : params_.tls.fingerprint.empty() ? " over TLS (certificate trusted by the CA store)"
                                                 : " over TLS (certificate fingerprint pinned)",
               params_.token.empty() ? "" : ", authenticated", params_.hello.device_id(),
               params_.hello.mode(), params_.hello.width_px(), params_.hello.height_px(),
               params_.hello.fps());
  v1::Envelope env;
  *env.mutable_handheld_hello() = params_.hello;
  ++pending_;
  enqueue(encodeFrame(env), false);
  ready_ = true;
  handshake_timer_.cancel();
}

std::string EditorLink::failed() const {
  std::lock_guard lock(fail_mutex_);
  return failed_;
}

void EditorLink::fail(const std::string& why) {
  {
    std::lock_guard lock(fail_mutex_);
    failed_ = why;
  }
  spdlog::error("editor {}:{}: {}; stopping", params_.host, params_.port, why);
  state_ = State::Stopped;
  ++generation_;
  ready_ = false;
  boost::system::error_code ec;
  retry_timer_.cancel();
  handshake_timer_.cancel();
  if (stream_) stream_->socket().close(ec);
  pending_ -= static_cast<int>(queue_.size());
  queue_.clear();
  writing_ = false;
}

void EditorLink::disconnect(const std::string& why) {
  if (state_ == State::Stopped) return;
  const bool was_connected = state_ == State::Connected;
  ++generation_;
  boost::system::error_code ec;
  if (stream_) stream_->socket().close(ec);
  pending_ -= static_cast<int>(queue_.size());
  dropped_ += queue_.size();
  queue_.clear();
  writing_ = false;
  ready_ = false;
  status_ = v1::HandheldStatus::STATE_UNSPECIFIED;
  if (was_connected) {
    spdlog::warn("editor {}:{} went away ({}); reconnecting", params_.host, params_.port, why);
    backoff_s_ = params_.min_backoff_s;
  } else if (!outage_logged_) {
    spdlog::warn("editor {}:{} unreachable ({}); retrying with backoff up to {} s", params_.host,
                 params_.port, why, params_.max_backoff_s);
    outage_logged_ = true;
  }
  scheduleReconnect();
}

void EditorLink::scheduleReconnect() {
  state_ = State::Connecting;
  retry_timer_.expires_after(
      std::chrono::microseconds(static_cast<std::int64_t>(backoff_s_ * 1e6)));
  backoff_s_ = std::min(params_.max_backoff_s, backoff_s_ * 2.0);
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
  std::string frame = encodeFrame(envelope);
  ++pending_;
  asio::post(io_, [self = shared_from_this(), f = std::move(frame)]() mutable {
    if (self->state_ != State::Connected || !self->ready_) {
      --self->pending_;
      ++self->dropped_;
      return;
    }
    self->enqueue(std::move(f), false);
  });
  return true;
}

void EditorLink::enqueue(std::string frame, bool front) {
  if (front) {
    ++pending_;
    queue_.push_front(std::move(frame));
  } else {
    queue_.push_back(std::move(frame));
  }
  // Keep the head (it may be in flight) and drop the oldest waiting vectors beyond the cap.
  while (queue_.size() > params_.max_queued + 1) {
    queue_.erase(queue_.begin() + 1);
    --pending_;
    ++dropped_;
  }
  writeNext();
}

void EditorLink::writeNext() {
  if (writing_ || queue_.empty() || state_ != State::Connected) return;
  writing_ = true;
  // The handlers hold the stream: a TLS stream must outlive its pending operations.
  asio::async_write(*stream_, asio::buffer(queue_.front()),
                    [self = shared_from_this(), gen = generation_, s = stream_](
                        const boost::system::error_code& ec, std::size_t) {
                      // The connection it was written on has ended: its queue is gone.
                      if (gen != self->generation_) return;
                      self->writing_ = false;
                      if (self->state_ == State::Stopped) return;
                      if (ec) {
                        self->disconnect(ec.message());
                        return;
                      }
                      self->queue_.pop_front();
                      --self->pending_;
                      ++self->sent_;
                      self->writeNext();
                    });
}

void EditorLink::readMore() {
  stream_->async_read_some(
      asio::buffer(read_buf_), [self = shared_from_this(), gen = generation_, s = stream_](
                                   const boost::system::error_code& ec, std::size_t n) {
        if (gen != self->generation_ || self->state_ != State::Connected) return;
        if (ec) {
          self->disconnect(ec == asio::error::eof ? "connection closed" : ec.message());
          return;
        }
        if (!self->decoder_.feed(std::span<const std::uint8_t>(self->read_buf_.data(), n))) {
          self->disconnect("oversized frame from the editor");
          return;
        }
        v1::Envelope env;
        for (;;) {
          const auto st = self->decoder_.next(env);
          if (st == FrameDecoder::Status::NeedMore) break;
          if (st == FrameDecoder::Status::Error) {
            self->disconnect(std::string("bad frame from the editor: ") +
                             std::string(frameErrorName(self->decoder_.error())));
            return;
          }
          self->handle(env);
        }
        self->readMore();
      });
}

void EditorLink::handle(const v1::Envelope& env) {
  if (env.has_handheld_status()) {
    const auto& st = env.handheld_status();
    if (st.state() != status_.load()) {
      spdlog::info("editor says: {}{}{} (injector {})", statusName(st.state()),
                   st.message().empty() ? "" : ": ", st.message(),
                   st.injector().empty() ? "none" : st.injector());
    }
    status_ = st.state();
    if (on_status) on_status(st);
  } else if (env.has_pair_response()) {
    const auto& r = env.pair_response();
    if (phase_ != Phase::Pairing) return;
    if (!r.ok()) return fail("pairing refused: " + r.message());
    if (r.token().size() < kMinSecretBytes) return fail("pairing answered with a short token");
    params_.token = r.token();
    params_.pair_code.clear();  // a code pairs once; reconnections authenticate
    spdlog::info("paired with the editor ({}); authenticating", r.message());
    if (on_paired) on_paired(params_.token);
    sendAuthStart();
  } else if (env.has_auth_challenge()) {
    const auto& ch = env.auth_challenge();
    if (phase_ != Phase::Auth) return disconnect("AuthChallenge out of place");
    if (ch.nonce().size() != kAuthNonceBytes ||
        !constantTimeEqual(ch.mac(), editorAuthMac(params_.token, params_.hello.device_id(),
                                                   counter_nonce_, ch.nonce())))
      return fail("the editor did not prove this handheld's token (another editor?)");
    v1::Envelope env2;
    auto* a = env2.mutable_auth_response();
    a->set_role("handheld");
    a->set_identity(params_.hello.device_id());
    a->set_mac(clientAuthMac(params_.token, "handheld", params_.hello.device_id(), ch.nonce(),
                             counter_nonce_));
    ++pending_;
    enqueue(encodeFrame(env2), false);
    sendHello();
  } else if (env.has_error()) {
    const auto code = env.error().code();
    if (code == v1::Error::ERROR_AUTH || code == v1::Error::ERROR_RATE_LIMIT ||
        code == v1::Error::ERROR_TLS_REQUIRED)
      return fail("refused: " + env.error().message());
    spdlog::warn("editor reports error {}: {}", static_cast<int>(env.error().code()),
                 env.error().message());
  } else if (env.has_clock_ping()) {
    v1::Envelope pong;
    auto* p = pong.mutable_clock_pong();
    p->set_id(env.clock_ping().id());
    p->set_t0_us(env.clock_ping().t0_us());
    p->set_t1_us(wallTimeUs());
    p->set_t2_us(wallTimeUs());
    ++pending_;
    enqueue(encodeFrame(pong), false);
  }
}

}  // namespace roomcast::handheld

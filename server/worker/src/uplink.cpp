#include "roomcast/worker/uplink.hpp"

#include <spdlog/spdlog.h>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/worker/latency_stats.hpp"
#include "roomcast/worker/worker_protocol.hpp"

namespace roomcast::worker {

namespace asio = boost::asio;
using asio::ip::tcp;
using boost::system::error_code;

namespace {

std::chrono::microseconds seconds(double s) {
  return std::chrono::microseconds(static_cast<std::int64_t>(std::max(0.0, s) * 1e6));
}

}  // namespace

Uplink::Uplink(Params params, Handlers handlers)
    : params_(std::move(params)),
      handlers_(std::move(handlers)),
      work_(asio::make_work_guard(io_)),
      connect_timer_(io_),
      reconnect_timer_(io_),
      handshake_timer_(io_),
      ping_timer_(io_),
      status_timer_(io_),
      resolver_(io_),
      backoff_(params_.backoff) {
  if (params_.tls.enabled) tls_context_ = makeTlsClientContext();
}

Uplink::~Uplink() {
  stop();
}

void Uplink::setHello(v1::WorkerHello hello) {
  std::lock_guard lock(mutex_);
  hello_ = std::move(hello);
}

void Uplink::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] {
    io_.run();
    io_cpu_s_.store(threadCpuSeconds());
  });
  asio::post(io_, [this] { connect(); });
}

void Uplink::stop() {
  if (!thread_.joinable()) return;
  asio::post(io_, [this] {
    stopping_ = true;
    for (auto* t :
         {&connect_timer_, &reconnect_timer_, &handshake_timer_, &ping_timer_, &status_timer_})
      t->cancel();
    resolver_.cancel();
    std::shared_ptr<FramedConnection> c;
    {
      std::lock_guard lock(mutex_);
      c = conn_;
    }
    if (c) c->close("worker stopping");
    work_.reset();
    // A peer that never acknowledges must not hold the shutdown.
    auto guard = std::make_shared<asio::steady_timer>(io_, std::chrono::seconds(1));
    guard->async_wait([this, guard](const error_code& ec) {
      if (!ec) io_.stop();
    });
  });
  thread_.join();
}

std::optional<std::int64_t> Uplink::editorOffsetUs() const {
  std::lock_guard lock(mutex_);
  if (!clock_.hasEstimate()) return std::nullopt;
  return clock_.offsetUs();
}

Uplink::Stats Uplink::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  s.clock_rounds = clock_.rounds();
  s.clock_offset_us = clock_.best().offset_us;
  s.clock_rtt_us = clock_.best().rtt_us;
  if (conn_) s.connection = conn_->stats();
  return s;
}

// ---------------------------------------------------------------- connecting

void Uplink::connect() {
  if (stopping_) return;
  {
    std::lock_guard lock(mutex_);
    ++stats_.connect_attempts;
  }
  ++attempts_in_outage_;
  auto socket = std::make_shared<tcp::socket>(io_);
  auto on_connect = [this, socket](const error_code& ec) {
    connect_timer_.cancel();
    if (stopping_) return;
    if (ec) {
      connectFailed(ec == asio::error::operation_aborted ? "connection timed out" : ec.message());
      return;
    }
    onTcpConnected(std::move(*socket));
  };
  connect_timer_.expires_after(seconds(params_.connect_timeout_s));
  connect_timer_.async_wait([socket](const error_code& ec) {
    if (!ec) {
      error_code ignored;
      socket->close(ignored);  // the pending connect completes with operation_aborted
    }
  });
  error_code ec;
  const auto address = asio::ip::make_address(params_.host, ec);
  if (!ec) {
    socket->async_connect(tcp::endpoint(address, params_.port), on_connect);
    return;
  }
  resolver_.async_resolve(
      params_.host, std::to_string(params_.port),
      [this, socket, on_connect](const error_code& rec, tcp::resolver::results_type results) {
        if (stopping_) return;
        if (rec) {
          connect_timer_.cancel();
          connectFailed("cannot resolve " + params_.host + ": " + rec.message());
          return;
        }
        asio::async_connect(
            *socket, results,
            [on_connect](const error_code& cec, const tcp::endpoint&) { on_connect(cec); });
      });
}

void Uplink::connectFailed(const std::string& reason) {
  scheduleReconnect(reason, false);
}

void Uplink::onTcpConnected(tcp::socket socket) {
  if (!tls_context_) return onConnected(MaybeTlsStream(std::move(socket)));
  auto stream = std::make_shared<MaybeTlsStream>(std::move(socket), *tls_context_);
  connect_timer_.expires_after(seconds(params_.connect_timeout_s));
  connect_timer_.async_wait([stream](const error_code& ec) {
    if (!ec) {
      error_code ignored;
      stream->socket().close(ignored);  // the pending handshake fails
    }
  });
  asyncTlsClientHandshake(
      stream, params_.host, params_.tls,
      [this, stream](const std::string& error, const std::string& fingerprint, bool) {
        connect_timer_.cancel();
        if (stopping_) return;
        if (!error.empty()) return connectFailed(error);
        spdlog::debug("TLS to editor {}:{}: certificate SHA-256 {} ({})", params_.host,
                      params_.port, fingerprint,
                      params_.tls.fingerprint.empty() ? "trusted by the CA store" : "pinned");
        onConnected(std::move(*stream));
      });
}

void Uplink::onConnected(MaybeTlsStream stream) {
  const bool tls = stream.isTls();
  FramedConnection::Options options;
  options.max_message_bytes = params_.max_message_bytes;
  options.max_queue_bytes = params_.max_queue_bytes;
  options.idle_timeout =
      std::chrono::milliseconds(static_cast<std::int64_t>(params_.idle_timeout_s * 1000));
  auto conn = std::make_shared<FramedConnection>(std::move(stream), options);
  const std::uint64_t gen = ++session_gen_;
  {
    std::lock_guard lock(mutex_);
    conn_ = conn;
    clock_.reset();
  }
  pings_sent_ = 0;
  updateReady();
  spdlog::info("Connected to editor {}:{}{}; {}", params_.host, params_.port,
               !tls                              ? ""
               : params_.tls.fingerprint.empty() ? " over TLS (certificate trusted by the CA store)"
                                                 : " over TLS (certificate fingerprint pinned)",
               params_.secret.empty() ? "sending hello" : "authenticating");
  EditorSession::Params sp;
  sp.editor = params_.host + ":" + std::to_string(params_.port);
  sp.camera_id = params_.camera_id;
  sp.secret = params_.secret;
  sp.channel_binding = conn->channelBinding();
  EditorSession::Callbacks cb;
  cb.send = [this](const v1::Envelope& env) { sendRaw(env, false); };
  cb.fail = [this](v1::Error::Code code, const std::string& message) {
    protocolError(code, message);
  };
  cb.hello = [this] {
    std::lock_guard lock(mutex_);
    return hello_;
  };
  cb.wall_us = [] { return wallTimeUs(); };
  cb.clock_round = [this](std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3) {
    onClockRound(t0, t1, t2, t3);
  };
  cb.streaming = [this, gen] { onStreaming(gen); };
  cb.on_config = handlers_.on_config;
  cb.on_hint = handlers_.on_hint;
  cb.on_stream_control = handlers_.on_stream_control;
  cb.on_model_sample = handlers_.on_model_sample;
  session_ = std::make_unique<EditorSession>(std::move(sp), std::move(cb));
  conn->start([this, gen](const v1::Envelope& e) { onMessage(gen, e); },
              [this, gen](const std::string& why) { onClosed(gen, why); });
  session_->begin();
  handshake_timer_.expires_after(seconds(params_.handshake_timeout_s));
  handshake_timer_.async_wait([this, gen](const error_code& ec) {
    if (ec || gen != session_gen_ || (session_ && session_->streaming())) return;
    protocolError(v1::Error::ERROR_UNEXPECTED, "no WorkerConfig within " +
                                                   std::to_string(params_.handshake_timeout_s) +
                                                   " s of connecting");
  });
  schedulePing(gen, 0);
}

// ---------------------------------------------------------------- clock and status

void Uplink::sendPing() {
  if (!session_) return;
  ++pings_sent_;
  session_->ping();
}

void Uplink::schedulePing(std::uint64_t gen, double delay_s) {
  ping_timer_.expires_after(seconds(delay_s));
  ping_timer_.async_wait([this, gen](const error_code& ec) {
    if (ec || gen != session_gen_ || stopping_) return;
    sendPing();
    schedulePing(gen, pings_sent_ < params_.clock_burst ? 0.1 : params_.clock_interval_s);
  });
}

void Uplink::scheduleStatus(std::uint64_t gen) {
  status_timer_.expires_after(seconds(params_.status_interval_s));
  status_timer_.async_wait([this, gen](const error_code& ec) {
    if (ec || gen != session_gen_ || stopping_) return;
    if (handlers_.camera_status) sendStatus(handlers_.camera_status());
    scheduleStatus(gen);
  });
}

void Uplink::updateReady() {
  std::lock_guard lock(mutex_);
  const bool streaming = conn_ && session_ && session_->streaming();
  streaming_.store(streaming);
  ready_.store(streaming && clock_.hasEstimate());
}

// ---------------------------------------------------------------- messages

void Uplink::onMessage(std::uint64_t gen, const v1::Envelope& e) {
  if (gen != session_gen_ || stopping_ || !session_) return;
  session_->onMessage(e);
}

void Uplink::onClockRound(std::int64_t t0, std::int64_t t1, std::int64_t t2, std::int64_t t3) {
  {
    std::lock_guard lock(mutex_);
    const bool first = !clock_.hasEstimate();
    const std::uint64_t steps = clock_.steps();
    const std::int64_t previous = clock_.offsetUs();
    clock_.addRound(t0, t1, t2, t3);
    if (first && clock_.hasEstimate()) {
      spdlog::info("Clock offset to editor {}:{} is {} us (round trip {} us)", params_.host,
                   params_.port, clock_.offsetUs(), clock_.best().rtt_us);
    } else if (clock_.steps() != steps) {
      spdlog::warn(
          "Clock offset to editor {}:{} jumped by {:.3f} s (a wall clock stepped); reports "
          "follow the new offset",
          params_.host, params_.port, static_cast<double>(clock_.offsetUs() - previous) * 1e-6);
    }
  }
  updateReady();
}

void Uplink::onStreaming(std::uint64_t gen) {
  handshake_timer_.cancel();
  backoff_.reset();
  {
    std::lock_guard lock(mutex_);
    ++stats_.sessions;
  }
  if (outage_logged_) {
    spdlog::info("Session with editor {}:{} resumed after {} attempts; streaming reports",
                 params_.host, params_.port, attempts_in_outage_);
  } else {
    spdlog::info("Session with editor {}:{} started; streaming reports", params_.host,
                 params_.port);
  }
  outage_logged_ = false;
  attempts_in_outage_ = 0;
  updateReady();
  if (handlers_.on_session) handlers_.on_session(true);
  if (handlers_.camera_status) sendStatus(handlers_.camera_status());
  scheduleStatus(gen);
}

void Uplink::protocolError(v1::Error::Code code, const std::string& message) {
  std::shared_ptr<FramedConnection> c;
  {
    std::lock_guard lock(mutex_);
    ++stats_.protocol_errors;
    c = conn_;
  }
  spdlog::warn("Bad message from editor {}:{}: {}; dropping the connection and reconnecting",
               params_.host, params_.port, printable(message, kLogMessageBytes));
  if (!c) return;
  v1::Envelope env;
  env.mutable_error()->set_code(code);
  env.mutable_error()->set_message(message);
  c->send(env);
  c->close(message);
}

void Uplink::onClosed(std::uint64_t gen, const std::string& reason) {
  if (gen != session_gen_) return;
  // The session object stays until the next connection (this may run inside its handlers);
  // the generation below keeps it from hearing anything more.
  const bool was_streaming = session_ && session_->streaming();
  ++session_gen_;  // stale timers of this connection do nothing
  handshake_timer_.cancel();
  ping_timer_.cancel();
  status_timer_.cancel();
  {
    std::lock_guard lock(mutex_);
    if (conn_) {
      const auto s = conn_->stats();
      stats_.connection = s;
    }
    conn_.reset();
  }
  updateReady();
  if (was_streaming && handlers_.on_session) handlers_.on_session(false);
  if (stopping_) return;
  scheduleReconnect(reason, was_streaming);
}

void Uplink::scheduleReconnect(const std::string& reason, bool was_streaming) {
  if (stopping_) return;
  const double delay = backoff_.nextDelayS();
  if (was_streaming) {
    spdlog::warn("Lost editor {}:{}: {}; capture and tracking go on, reconnecting in {:.2f} s",
                 params_.host, params_.port, reason, delay);
    outage_logged_ = true;
  } else if (!outage_logged_) {
    spdlog::warn(
        "Cannot reach editor {}:{}: {}; retrying with backoff (at most every {:.0f} s), logging "
        "again "
        "when it answers",
        params_.host, params_.port, reason, params_.backoff.max_s);
    outage_logged_ = true;
  } else {
    spdlog::debug("Editor {}:{} still unreachable: {}; next try in {:.2f} s", params_.host,
                  params_.port, reason, delay);
  }
  reconnect_timer_.expires_after(seconds(delay));
  reconnect_timer_.async_wait([this](const error_code& ec) {
    if (!ec) connect();
  });
}

// ---------------------------------------------------------------- sending

bool Uplink::sendRaw(const v1::Envelope& envelope, bool droppable) {
  std::shared_ptr<FramedConnection> c;
  {
    std::lock_guard lock(mutex_);
    c = conn_;
  }
  return c && c->send(envelope, droppable);
}

bool Uplink::sendReport(const v1::Envelope& envelope) {
  const bool ok = ready_.load() && sendRaw(envelope, false);
  std::lock_guard lock(mutex_);
  ok ? ++stats_.reports_sent : ++stats_.not_sent;
  return ok;
}

bool Uplink::sendFrame(const v1::Envelope& envelope) {
  const bool ok = ready_.load() && sendRaw(envelope, true);
  if (ok) {
    std::lock_guard lock(mutex_);
    envelope.frame().kind() == v1::FRAME_KIND_FULL ? ++stats_.full_frames_sent
                                                   : ++stats_.thumbnails_sent;
  }
  return ok;
}

bool Uplink::sendSampleResult(const v1::Envelope& envelope) {
  return ready_.load() && sendRaw(envelope, true);
}

bool Uplink::sendStatus(const v1::CameraStatus& status) {
  if (!streaming_.load()) return false;
  v1::Envelope env;
  *env.mutable_camera_status() = status;
  env.mutable_camera_status()->set_camera_id(params_.camera_id);
  return sendRaw(env, false);
}

}  // namespace roomcast::worker

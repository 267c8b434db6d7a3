#include "roomcast/worker/editor_session.hpp"

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/worker/worker_protocol.hpp"

namespace roomcast::worker {

namespace {

const char* bodyName(const v1::Envelope& e) {
  const auto* field =
      v1::Envelope::descriptor()->FindFieldByNumber(static_cast<int>(e.body_case()));
  return field ? field->name().c_str() : "empty";
}

}  // namespace

EditorSession::EditorSession(Params params, Callbacks callbacks)
    : params_(std::move(params)), cb_(std::move(callbacks)) {}

void EditorSession::begin() {
  if (params_.secret.empty()) {
    phase_ = Phase::AwaitConfig;
    sendHello();
    return;
  }
  phase_ = Phase::Auth;
  counter_nonce_ = randomBytes(kAuthNonceBytes);
  v1::Envelope env;
  auto* auth = env.mutable_auth_response();
  auth->set_role("worker");
  auth->set_identity(params_.camera_id);
  auth->set_counter_nonce(counter_nonce_);
  auth->set_protocol_version(kProtocolVersion);
  if (cb_.send) cb_.send(env);
}

void EditorSession::sendHello() {
  v1::Envelope env;
  if (cb_.hello) *env.mutable_worker_hello() = cb_.hello();
  env.mutable_worker_hello()->set_protocol_version(kProtocolVersion);
  env.mutable_worker_hello()->set_camera_id(params_.camera_id);
  if (cb_.send) cb_.send(env);
}

void EditorSession::ping() {
  if (phase_ == Phase::Failed) return;
  v1::Envelope env;
  const std::uint64_t id = ++ping_id_;
  const std::int64_t t0 = cb_.wall_us ? cb_.wall_us() : 0;
  env.mutable_clock_ping()->set_id(id);
  env.mutable_clock_ping()->set_t0_us(t0);
  pings_[id] = t0;
  while (pings_.size() > 16) pings_.erase(pings_.begin());  // never answered: forget
  if (cb_.send) cb_.send(env);
}

void EditorSession::fail(v1::Error::Code code, const std::string& message) {
  phase_ = Phase::Failed;
  if (cb_.fail) cb_.fail(code, message);
}

void EditorSession::onMessage(const v1::Envelope& e) {
  if (phase_ == Phase::Failed) return;  // nothing is read after a protocol error
  const auto now = [this] { return cb_.wall_us ? cb_.wall_us() : 0; };
  switch (e.body_case()) {
    case v1::Envelope::BODY_NOT_SET:
      return;  // keep-alive
    case v1::Envelope::kClockPing: {
      const std::int64_t t1 = now();
      v1::Envelope pong;
      pong.mutable_clock_pong()->set_id(e.clock_ping().id());
      pong.mutable_clock_pong()->set_t0_us(e.clock_ping().t0_us());
      pong.mutable_clock_pong()->set_t1_us(t1);
      pong.mutable_clock_pong()->set_t2_us(now());
      if (cb_.send) cb_.send(pong);
      return;
    }
    case v1::Envelope::kClockPong: {
      const std::int64_t t3 = now();
      const auto& p = e.clock_pong();
      const auto it = pings_.find(p.id());
      // Only pongs to our own pings count; the echoed t0 must match what we sent.
      if (it == pings_.end() || it->second != p.t0_us()) return;
      const std::int64_t t0 = it->second;
      pings_.erase(it);
      if (cb_.clock_round) cb_.clock_round(t0, p.t1_us(), p.t2_us(), t3);
      return;
    }
    case v1::Envelope::kAuthChallenge: {
      if (phase_ != Phase::Auth)
        return fail(v1::Error::ERROR_UNEXPECTED, "AuthChallenge outside authentication");
      const auto& ch = e.auth_challenge();
      if (auto problem = protocolVersionProblem(ch.protocol_version(), "editor", "worker");
          !problem.empty())
        return fail(v1::Error::ERROR_PROTOCOL_VERSION, problem);
      if (ch.nonce().size() != kAuthNonceBytes ||
          !constantTimeEqual(
              ch.mac(), editorAuthMac(params_.secret, params_.camera_id, counter_nonce_, ch.nonce(),
                                      params_.channel_binding))) {
        return fail(v1::Error::ERROR_AUTH,
                    params_.channel_binding.empty()
                        ? "the editor did not prove the room secret (this worker's "
                          "--secret-file differs, or it is not the room's editor)"
                        : "the editor did not prove the room secret on this TLS session (this "
                          "worker's --secret-file differs, it is not the room's editor, or a "
                          "relay sits between them)");
      }
      v1::Envelope env;
      auto* auth = env.mutable_auth_response();
      auth->set_role("worker");
      auth->set_identity(params_.camera_id);
      auth->set_mac(clientAuthMac(params_.secret, "worker", params_.camera_id, ch.nonce(),
                                  counter_nonce_, params_.channel_binding));
      if (cb_.send) cb_.send(env);
      phase_ = Phase::AwaitConfig;
      spdlog::info("Editor {} proved the room secret{}; sending hello", params_.editor,
                   params_.channel_binding.empty() ? "" : " on this TLS session");
      sendHello();
      return;
    }
    case v1::Envelope::kWorkerConfig: {
      if (phase_ == Phase::Auth)
        return fail(v1::Error::ERROR_UNEXPECTED, "WorkerConfig before authentication");
      const std::string problem = checkWorkerConfig(e.worker_config(), params_.camera_id);
      if (!problem.empty()) return fail(v1::Error::ERROR_BAD_VALUE, problem);
      if (cb_.on_config) cb_.on_config(e.worker_config());
      if (phase_ != Phase::Streaming) {
        phase_ = Phase::Streaming;
        if (cb_.streaming) cb_.streaming();
      }
      return;
    }
    case v1::Envelope::kReinitHint: {
      if (phase_ != Phase::Streaming)
        return fail(v1::Error::ERROR_UNEXPECTED, "ReinitHint before WorkerConfig");
      const std::string problem = checkReinitHint(e.reinit_hint());
      if (!problem.empty()) return fail(v1::Error::ERROR_BAD_VALUE, problem);
      if (!e.reinit_hint().camera_id().empty() &&
          e.reinit_hint().camera_id() != params_.camera_id) {
        spdlog::debug("Ignoring a ReinitHint for camera {}",
                      printable(e.reinit_hint().camera_id()));
        return;
      }
      if (cb_.on_hint) cb_.on_hint(e.reinit_hint());
      return;
    }
    case v1::Envelope::kStreamControl: {
      if (phase_ != Phase::Streaming)
        return fail(v1::Error::ERROR_UNEXPECTED, "StreamControl before WorkerConfig");
      const std::string problem = checkStreamControl(e.stream_control());
      if (!problem.empty()) return fail(v1::Error::ERROR_BAD_VALUE, problem);
      if (cb_.on_stream_control) cb_.on_stream_control(e.stream_control());
      return;
    }
    case v1::Envelope::kModelSample: {
      if (phase_ != Phase::Streaming)
        return fail(v1::Error::ERROR_UNEXPECTED, "ModelSample before WorkerConfig");
      const std::string problem = checkModelSample(e.model_sample());
      if (!problem.empty()) return fail(v1::Error::ERROR_BAD_VALUE, problem);
      if (!e.model_sample().camera_id().empty() &&
          e.model_sample().camera_id() != params_.camera_id) {
        spdlog::debug("Ignoring a ModelSample for camera {}",
                      printable(e.model_sample().camera_id()));
        return;
      }
      if (cb_.on_model_sample) cb_.on_model_sample(e.model_sample());
      return;
    }
    case v1::Envelope::kError:
      spdlog::warn("Editor {} reported an error: {} ({})", params_.editor,
                   printable(e.error().message(), kLogMessageBytes),
                   v1::Error::Code_Name(e.error().code()));
      return;  // the editor closes the connection; the owner reconnects then
    default:
      return fail(v1::Error::ERROR_UNEXPECTED,
                  std::string("unexpected ") + bodyName(e) + " from the editor");
  }
}

}  // namespace roomcast::worker

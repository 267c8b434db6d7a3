// libFuzzer target: the worker's handling of what the editor sends — its session logic
// (EditorSession::onMessage: the challenge and its version, WorkerConfig, ReinitHint,
// StreamControl, clock rounds, Error) and what the worker does with an accepted WorkerConfig
// and hint (Worker::applyPending's steps: the calibration YAML parsed and fitted to the frames,
// the geometry cue, the tracker's parameters and target models, the hint given to the
// tracker). The input: one flags byte (bit 0: the worker has a room secret; bit 1: the
// connection is TLS with a channel binding), then records [length (2 bytes LE)] [Envelope
// bytes]; a record that does not parse is skipped (the FrameDecoder closed such an editor).
// Length 0xffff is "the editor proves the room secret now": the harness answers the worker's
// AuthResponse with a correct AuthChallenge (the fuzzer cannot compute HMACs), so the rest of
// the session is reachable with a secret too. After a protocol error the session is started
// again (the worker reconnects).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/worker/editor_session.hpp"
#include "roomcast/worker/worker_protocol.hpp"

namespace v1 = roomcast::v1;
using namespace roomcast::worker;

namespace {

const std::string kSecret = "fuzz-room-secret-0123456789";
const std::string kBinding(32, 'b');

// What the Worker keeps between messages (its tracking thread's state).
struct WorkerState {
  std::unique_ptr<roomcast::tracking::Tracker> tracker;
  std::optional<roomcast::tracking::GeometryPrior> geometry;

  void applyConfig(const v1::WorkerConfig& config) {
    ConfigGeometry g = geometryFromConfig(config, "cam1", cv::Size(640, 480), "fuzz");
    if (g.action == ConfigGeometry::Action::Clear) geometry.reset();
    if (g.action == ConfigGeometry::Action::Set) {
      geometry = std::move(g.prior);
      // The cue's arithmetic on a hostile calibration.
      (void)geometry->distanceM(roomcast::tracking::Ellipse{320, 240, 20, 26});
    }
    roomcast::tracking::Tracker::Params params;
    std::vector<roomcast::tracking::TargetModel> models;
    std::string error;
    if (!trackerSetupFromConfig(config, params, models, error) || models.empty()) return;
    if (!roomcast::tracking::Tracker::validate(params, models).empty()) return;
    if (params.num_particles > 4000) return;  // valid, only slow: not what is fuzzed here
    tracker = roomcast::tracking::Tracker::create(params, std::move(models));
    tracker->setGeometry(geometry);
  }

  void applyHint(const v1::ReinitHint& h) {
    if (!tracker) return;
    const cv::Size2d axes(h.hx_px(), h.hy_px());
    if (h.kind() == v1::ReinitHint::KIND_LINE)
      tracker->hintLine(h.line_a(), h.line_b(), h.line_c(), h.line_sigma_px(), h.fraction(), axes);
    else
      tracker->hintPoint(cv::Point2d(h.x_px(), h.y_px()),
                         cv::Matx22d(h.cov_xx(), h.cov_xy(), h.cov_xy(), h.cov_yy()), h.fraction(),
                         axes);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);
    return true;
  }();
  (void)quiet;
  if (size < 1) return 0;
  const bool secret = data[0] & 1;
  const bool tls = data[0] & 2;
  WorkerState worker;
  v1::Envelope first;  // the session's first message (the AuthResponse with a secret)
  bool failed = false;
  std::int64_t clock_us = 1'700'000'000'000'000;
  std::unique_ptr<EditorSession> session;
  auto start = [&] {
    EditorSession::Params p;
    p.editor = "fuzz:7700";
    p.camera_id = "cam1";
    p.secret = secret ? kSecret : std::string();
    p.channel_binding = tls ? kBinding : std::string();
    EditorSession::Callbacks cb;
    bool first_sent = false;
    cb.send = [&, first_sent](const v1::Envelope& e) mutable {
      if (!first_sent) first = e;
      first_sent = true;
    };
    cb.fail = [&](v1::Error::Code, const std::string&) { failed = true; };
    cb.wall_us = [&] { return clock_us += 1000; };
    cb.hello = [] {
      v1::WorkerHello h;
      h.set_width_px(640);
      h.set_height_px(480);
      return h;
    };
    cb.on_config = [&](const v1::WorkerConfig& c) { worker.applyConfig(c); };
    cb.on_hint = [&](const v1::ReinitHint& h) { worker.applyHint(h); };
    cb.on_stream_control = [](const v1::StreamControl&) {};
    cb.clock_round = [](std::int64_t, std::int64_t, std::int64_t, std::int64_t) {};
    failed = false;
    session = std::make_unique<EditorSession>(std::move(p), std::move(cb));
    session->begin();
    session->ping();
  };
  start();
  std::size_t at = 1;
  int records = 0;
  while (at + 2 <= size && records++ < 64) {
    const std::size_t len = data[at] | (data[at + 1] << 8);
    at += 2;
    if (failed) start();
    if (len == 0xffff) {
      if (!first.has_auth_response()) continue;
      const auto& a = first.auth_response();
      const std::string nonce(roomcast::kAuthNonceBytes, 'n');
      v1::Envelope ch;
      ch.mutable_auth_challenge()->set_nonce(nonce);
      ch.mutable_auth_challenge()->set_protocol_version(roomcast::kProtocolVersion);
      ch.mutable_auth_challenge()->set_mac(roomcast::editorAuthMac(
          kSecret, a.identity(), a.counter_nonce(), nonce, tls ? kBinding : std::string()));
      session->onMessage(ch);
      continue;
    }
    const std::size_t n = std::min(len, size - at);
    v1::Envelope env;
    const bool ok = env.ParseFromArray(data + at, static_cast<int>(n));
    at += n;
    if (ok) session->onMessage(env);
  }
  return 0;
}

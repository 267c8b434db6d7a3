#include "roomcast/editor/editor_core.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/log.hpp"

#include <nlohmann/json.hpp>

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

const char* bodyName(v1::Envelope::BodyCase c) {
  const auto* field = v1::Envelope::descriptor()->FindFieldByNumber(static_cast<int>(c));
  return field ? field->name().c_str() : "empty";
}

std::vector<std::string> cameraIds(const RoomConfig& room) {
  std::vector<std::string> ids;
  for (const auto& c : room.cameras) ids.push_back(c.id);
  return ids;
}

// The hello was served: the Server lifts the connection's pre-authentication limits.
void notifyAdmitted(Peer& peer) {
  if (peer.role != PeerRole::Unknown && !peer.closing && peer.link.admitted) peer.link.admitted();
}

CameraRegistry::Params registryParams(const RoomConfig& room) {
  CameraRegistry::Params p;
  p.max_image_pixels = room.editor.max_image_pixels;
  return p;
}

}  // namespace

EditorCore::EditorCore(const RoomConfig& room, std::vector<v1::TargetModel> models,
                       EditorOutputs outputs, input::MouseService* mouse, EditorAuth auth)
    : room_(room),
      outputs_(std::move(outputs)),
      peers_(counters_),
      registry_(registryParams(room_), cameraIds(room_)),
      direction_(room_, registry_, peers_, outputs_, counters_),
      ingest_(room_, std::move(models), registry_, peers_, direction_, outputs_),
      handhelds_(mouse, peers_, counters_),
      auth_(room_, std::move(auth), peers_, counters_),
      reporter_(
          EditorParts{room_, registry_, peers_, direction_, ingest_, handhelds_, auth_, outputs_},
          counters_) {}

EditorCore::~EditorCore() = default;

void EditorCore::onConnect(PeerId id, PeerLink link, const std::string& address, EditorTime now) {
  std::lock_guard lock(mutex_);
  Peer& peer = peers_.add(id);
  peer.link = std::move(link);
  peer.address = address;
  peer.connected_mono_us = now.mono_us;
  peer.flood =
      FloodLimit({room_.editor.max_messages_per_s, room_.editor.max_bytes_per_s}, now.mono_us);
  ++counters_.peers_accepted;
  spdlog::debug("Connection {} from {}: waiting for its hello", id, address);
}

void EditorCore::onMessage(PeerId id, const v1::Envelope& env, EditorTime now) {
  std::lock_guard lock(mutex_);
  Peer* found = peers_.find(id);
  if (!found || found->closing) return;
  Peer& peer = *found;
  // Every message counts against the peer's budget, keep-alives and pings included: one
  // connection must not be able to keep the io thread busy for the others.
  if (const auto verdict = peer.flood.admit(env.ByteSizeLong() + 4, now.mono_us);
      verdict != FloodLimit::Verdict::Ok)
    return peers_.floodClose(id, peer, peer.flood.describe(verdict));
  using B = v1::Envelope::BodyCase;
  const B body = env.body_case();
  const bool worker = peer.role == PeerRole::Worker, handheld = peer.role == PeerRole::Handheld;
  switch (body) {
    case B::BODY_NOT_SET:  // keep-alive
      return;
    case B::kClockPing: {
      v1::Envelope pong;
      auto* p = pong.mutable_clock_pong();
      p->set_id(env.clock_ping().id());
      p->set_t0_us(env.clock_ping().t0_us());
      p->set_t1_us(now.wall_us);
      p->set_t2_us(now.wall_us);
      ++counters_.clock_pongs;
      if (peer.link.send) peer.link.send(pong, false);
      return;
    }
    case B::kClockPong:
      return;  // the editor sends no pings of its own
    case B::kError:
      spdlog::warn("Connection {} from {} reports an error: {} ({})", id, peer.address,
                   printable(env.error().message(), kLogMessageBytes),
                   v1::Error::Code_Name(env.error().code()));
      return;
    case B::kWorkerHello:
      if (peer.role != PeerRole::Unknown)
        return peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                                    "second hello on one connection");
      if (!auth_.admitWorkerHello(id, peer, env.worker_hello())) return;
      ingest_.onHello(id, peer, env.worker_hello(), now);
      return notifyAdmitted(peer);
    case B::kHandheldHello:
      if (peer.role != PeerRole::Unknown)
        return peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                                    "second hello on one connection");
      if (!auth_.admitHandheldHello(id, peer, env.handheld_hello())) return;
      handhelds_.onHello(id, peer, env.handheld_hello());
      return notifyAdmitted(peer);
    case B::kTrackReport:
      if (!worker) break;
      return ingest_.onReport(peer, env.track_report(), now);
    case B::kFrame:
      if (!worker) break;
      return ingest_.onFrame(peer, env.frame(), now);
    case B::kCameraStatus:
      if (!worker) break;
      return ingest_.onStatus(peer, env.camera_status());
    case B::kModelSampleResult:
      if (!worker) break;
      return ingest_.onModelSampleResult(peer, env.model_sample_result(), now);
    case B::kMotionVector:
      if (!handheld) break;
      return handhelds_.onMotion(id, peer, env.motion_vector(), now);
    case B::kImuSample:
      if (!handheld) break;
      return handhelds_.onImu(peer, env.imu_sample());
    case B::kFaceObservation:
      if (!handheld) break;
      return handhelds_.onFace(peer, env.face_observation(), now);
    case B::kAuthResponse:
      return auth_.onAuthResponse(id, peer, env.auth_response());
    case B::kPairRequest:
      return auth_.onPairRequest(id, peer, env.pair_request(), now);
    default:
      return peers_.protocolError(
          id, peer, v1::Error::ERROR_UNEXPECTED,
          fmt::format("{} goes from the editor to peers, not back", bodyName(body)));
  }
  peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                       fmt::format("{} before {}", bodyName(body),
                                   peer.role == PeerRole::Unknown ? "a hello" : "the right hello"));
}

void EditorCore::onClose(PeerId id, const std::string& reason, EditorTime now) {
  std::lock_guard lock(mutex_);
  const std::optional<Peer> peer = peers_.remove(id);
  if (!peer) return;
  auth_.onClose(id, *peer, reason);
  reporter_.onClose(id, *peer);
  if (peer->role == PeerRole::Worker)
    ingest_.onClose(*peer, reason, now);
  else if (peer->role == PeerRole::Handheld)
    handhelds_.onClose(id, *peer, reason);
}

void EditorCore::viewersChanged(EditorTime /*now*/) {
  std::lock_guard lock(mutex_);
  direction_.updateStreamControl();
}

void EditorCore::stopProgramme() {
  std::lock_guard lock(mutex_);
  direction_.stopProgramme();
}

void EditorCore::tick(EditorTime now) {
  std::lock_guard lock(mutex_);
  const auto handshake_us = static_cast<std::int64_t>(room_.editor.handshake_timeout_s * 1e6);
  for (auto& [id, peer] : peers_.all()) {
    if (peer.role == PeerRole::Unknown && !peer.closing &&
        now.mono_us - peer.connected_mono_us > handshake_us) {
      ++counters_.handshake_timeouts;
      peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                           fmt::format("no hello (authentication included) within {:.1f} s",
                                       room_.editor.handshake_timeout_s));
    }
  }
  auth_.tick(now);
  direction_.direct(now);  // a silent camera becomes offline, and the director reacts
  handhelds_.tick(now);
  reporter_.tick(now);
}

void EditorCore::setCameraTargetModels(
    std::map<std::string, std::vector<v1::TargetModel>> per_camera) {
  std::lock_guard lock(mutex_);
  ingest_.setCameraTargetModels(std::move(per_camera));
}

void EditorCore::setLearntModels(
    const std::map<std::string, std::vector<v1::TargetModel>>& learnt) {
  std::lock_guard lock(mutex_);
  ingest_.setLearntModels(learnt);
}

std::string EditorCore::pairingCode(EditorTime now) const {
  std::lock_guard lock(mutex_);
  return auth_.pairingCode(now);
}

std::string EditorCore::openPairingWindow(EditorTime now, const std::string& who) {
  std::lock_guard lock(mutex_);
  return auth_.openPairingWindow(now, who);
}

bool EditorCore::revokeHandheld(const std::string& id, EditorTime /*now*/) {
  std::lock_guard lock(mutex_);
  if (!auth_.revoke(id)) return false;
  handhelds_.flushStatus();
  return true;
}

EditorCore::OperatorReply EditorCore::operatorRequest(std::string_view body, const std::string& who,
                                                      EditorTime now) {
  std::lock_guard lock(mutex_);
  OperatorReply reply;
  std::string error;
  const auto command = parseOperatorCommand(body, error);
  if (!command) {
    reply.status = OperatorReply::Status::BadRequest;
    reply.message = error;
  } else {
    const OperatorOutcome out = direction_.applyOperator(*command, who, now);
    reply.message = out.message;
    if (out.error == OperatorOutcome::Error::UnknownCamera)
      reply.status = OperatorReply::Status::UnknownCamera;
    else if (out.error == OperatorOutcome::Error::Unavailable)
      reply.status = OperatorReply::Status::Unavailable;
  }
  if (reply.status == OperatorReply::Status::Ok) {
    ++counters_.operator_actions;
  } else {
    ++counters_.operator_refused;
    spdlog::warn("Operator request from {} refused: {} ({} refused in all)", who, reply.message,
                 counters_.operator_refused);
  }
  reply.operator_ = reporter_.operatorJson();
  return reply;
}

EditorCore::EnrolReply EditorCore::enrolRequest(std::string_view body, const std::string& who,
                                                EditorTime now) {
  std::lock_guard lock(mutex_);
  EnrolReply reply;
  const auto j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    reply = {400, "the body is not a JSON object"};
  } else if (!j.contains("camera") || !j["camera"].is_string() || !j.contains("x") ||
             !j["x"].is_number() || !j.contains("y") || !j["y"].is_number()) {
    reply = {400, "the body needs \"camera\" (a string), \"x\" and \"y\" (numbers)"};
  } else if (j.size() != 3) {
    reply = {400, "the body has a key other than camera, x and y"};
  } else {
    int code = 400;
    reply.message = ingest_.enrolAt(j["camera"].get<std::string>(), j["x"].get<double>(),
                                    j["y"].get<double>(), who, now, code);
    reply.status = code;
    if (code == 200) reply.message = "asked the worker for the model";
  }
  if (reply.status == 200) {
    ++counters_.enrolments;
  } else {
    ++counters_.enrol_refused;
    spdlog::warn("Enrolment request from {} refused: {} ({} refused in all)", who, reply.message,
                 counters_.enrol_refused);
  }
  return reply;
}

std::string EditorCore::onAir() const {
  std::lock_guard lock(mutex_);
  return direction_.onAir();
}

std::vector<Cut> EditorCore::cuts() const {
  std::lock_guard lock(mutex_);
  return direction_.cuts();
}

EditorCounters EditorCore::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

double EditorCore::latencyMsPercentile(double p) const {
  std::lock_guard lock(mutex_);
  return direction_.programme().latencyMsPercentile(p);
}

std::uint64_t EditorCore::programmeFrames() const {
  std::lock_guard lock(mutex_);
  return direction_.programme().framesOut();
}

double EditorCore::ingressBytesPerS() const {
  std::lock_guard lock(mutex_);
  return reporter_.ingressBytesPerS();
}

std::vector<CameraMetrics> EditorCore::cameraMetrics(EditorTime now) const {
  std::lock_guard lock(mutex_);
  return reporter_.cameraMetrics(now);
}

nlohmann::json EditorCore::stateJson(EditorTime now) const {
  std::lock_guard lock(mutex_);
  return reporter_.stateJson(now);
}

}  // namespace roomcast::editor

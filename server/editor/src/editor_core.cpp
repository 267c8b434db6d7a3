#include "roomcast/editor/editor_core.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/tracker_params.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

constexpr double kHistoryHz = 4.0;       // rho samples per second for the dashboard plot
constexpr double kHistoryS = 60.0;       // the plot's time span
constexpr double kIngressWindowS = 5.0;  // ingress rate averaged over this
constexpr std::int64_t kHandoverMaxAgeUs = 500'000;  // an older full frame is not "feeding"

DirectorParams directorParams(const RoomConfig& room) {
  DirectorParams p;
  p.min_shot_s = room.director.min_shot_s;
  p.switch_margin = room.director.switch_margin;
  p.switch_hold_s = room.director.switch_hold_s;
  p.lost_grace_s = room.director.lost_grace_s;
  p.degraded_hold_s = room.director.degraded_hold_s;
  p.wide_camera = room.director.wide_camera;
  // Pose-aware scoring only with a head pose (headpose.enabled) to score with.
  p.face_angle_weight = room.headpose.enabled ? room.director.face_angle_weight : 0.0;
  if (p.wide_camera.empty())
    for (const auto& c : room.cameras)
      if (c.wide) {
        p.wide_camera = c.id;
        break;
      }
  return p;
}

EpipolarParams epipolarParams(const RoomConfig& room) {
  EpipolarParams p;
  p.enabled = room.epipolar.enabled;
  p.hint_rate_hz = room.epipolar.hint_rate_hz;
  p.line_sigma_px = room.epipolar.line_sigma_px;
  p.hint_fraction = room.epipolar.hint_fraction;
  p.disagreement_sigmas = room.epipolar.disagreement_sigmas;
  p.disagreement_fraction = room.epipolar.disagreement_fraction;
  return p;
}

std::vector<std::string> cameraIds(const RoomConfig& room) {
  std::vector<std::string> ids;
  for (const auto& c : room.cameras) ids.push_back(c.id);
  return ids;
}

std::vector<CameraModel> cameraModels(const RoomConfig& room) {
  std::vector<CameraModel> models;
  for (const auto& c : room.cameras) {
    CameraModel m = cameraModel(room, c);
    m.id = c.id;
    models.push_back(std::move(m));
  }
  return models;
}

// rho of E[S] against the front model ("front"; else the first model).
double frontRho(const v1::TrackReport& r) {
  for (const auto& s : r.scores())
    if (s.view() == "front") return s.rho();
  return r.scores_size() > 0 ? r.scores(0).rho() : 0.0;
}

const char* bodyName(v1::Envelope::BodyCase c) {
  const auto* field = v1::Envelope::descriptor()->FindFieldByNumber(static_cast<int>(c));
  return field ? field->name().c_str() : "empty";
}

const char* statusName(v1::TrackStatus s) {
  switch (s) {
    case v1::TRACK_STATUS_SEARCHING:
      return "searching";
    case v1::TRACK_STATUS_TRACKING:
      return "tracking";
    case v1::TRACK_STATUS_LOST:
      return "lost";
    default:
      return "unknown";
  }
}

}  // namespace

EditorCore::EditorCore(const RoomConfig& room, std::vector<v1::TargetModel> models,
                       EditorOutputs outputs, input::MouseService* mouse, EditorAuth auth)
    : room_(room),
      models_(std::move(models)),
      outputs_(std::move(outputs)),
      mouse_(mouse),
      registry_(CameraRegistry::Params{}, cameraIds(room)),
      director_(directorParams(room), cameraIds(room)),
      coordinator_(epipolarParams(room), cameraModels(room)),
      programme_(room.output),
      auth_(std::move(auth)) {
  for (const auto& c : room_.cameras) {
    CameraModel m = cameraModel(room_, c);  // throws naming the calibration file
    m.id = c.id;
    calibration_yaml_[c.id] = cameraToYaml(m);
    camera_models_[c.id] = std::move(m);
  }
  if (room_.headpose.enabled) {
    std::vector<CameraModel> cams;
    HeadPoseServiceParams hp;
    hp.pair_window_ms = room_.epipolar.pair_window_ms;
    hp.max_speed_m_s = room_.headpose.max_speed_m_s;
    hp.reacquire_after_s = room_.headpose.reacquire_after_s;
    hp.colour_centre_in_head_m = room_.headpose.colour_centre_in_head_m;
    hp.room_min_m = {-1.0, -1.0, -0.5};
    hp.room_max_m = {room_.scene.room_size_m[0] + 1.0, room_.scene.room_size_m[1] + 1.0,
                     room_.scene.room_size_m[2] + 0.5};
    for (const auto& [id, m] : camera_models_) {
      cams.push_back(m);
      for (int k = 0; k < 3; ++k) {  // a real room may be larger than the synthetic one
        hp.room_min_m[k] = std::min(hp.room_min_m[k], m.centre()[k] - 1.0);
        hp.room_max_m[k] = std::max(hp.room_max_m[k], m.centre()[k] + 1.0);
      }
    }
    head_pose_ = std::make_unique<HeadPoseService>(std::move(cams), hp);
    head_pose_->start();
    spdlog::info(
        "Head pose on: head crops from the two best tracking cameras, {} per s; "
        "director face_angle_weight {:.2f}",
        room_.headpose.crop_fps, directorParams(room_).face_angle_weight);
  }
  if (mouse_) {
    // Called synchronously from inside MouseService calls, which the core makes with its
    // mutex held on its own thread: queue, and send after the call (flushHandheldStatus).
    mouse_->setStatusListener([this](input::SessionId id, const v1::HandheldStatus& status) {
      pending_handheld_status_.emplace_back(id, status);
    });
  }
}

EditorCore::~EditorCore() {
  if (head_pose_) head_pose_->stop();
  if (mouse_) mouse_->setStatusListener({});
}

void EditorCore::onConnect(PeerId id, PeerLink link, const std::string& address,
                           std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  Peer& peer = peers_[id];
  peer.link = std::move(link);
  peer.address = address;
  peer.connected_us = now_us;
  peer.flood = FloodLimit({room_.editor.max_messages_per_s, room_.editor.max_bytes_per_s}, now_us);
  ++counters_.peers_accepted;
  spdlog::debug("Connection {} from {}: waiting for its hello", id, address);
}

void EditorCore::protocolError(PeerId id, Peer& peer, v1::Error::Code code,
                               const std::string& message) {
  ++counters_.protocol_errors;
  spdlog::warn("Closing connection {} from {}{}: {}", id, peer.address,
               peer.camera_id.empty() ? "" : " (" + peer.camera_id + ")", message);
  v1::Envelope env;
  env.mutable_error()->set_code(code);
  env.mutable_error()->set_message(message);
  if (peer.link.send) peer.link.send(env, false);
  peer.closing = true;
  if (peer.link.close) peer.link.close(message);
}

void EditorCore::floodClose(PeerId id, Peer& peer, const std::string& why) {
  ++counters_.flood_closed;
  const std::string who = peer.camera_id.empty()
                              ? (peer.auth_identity.empty() ? "" : " (" + peer.auth_identity + ")")
                              : " (" + peer.camera_id + ")";
  spdlog::warn("Closing connection {} from {}{}: flood, {}; other sessions continue", id,
               peer.address, who, why);
  v1::Envelope env;
  env.mutable_error()->set_code(v1::Error::ERROR_RATE_LIMIT);
  env.mutable_error()->set_message("flood: " + why);
  if (peer.link.send) peer.link.send(env, false);
  peer.closing = true;
  if (peer.link.close) peer.link.close("flood: " + why);
}

void EditorCore::rejectValue(Peer& peer, const std::string& what, const std::string& why) {
  ++counters_.rejected_values;
  // One line for the first rejection, then one per hundred: a broken worker must not
  // flood the log.
  if (counters_.rejected_values % 100 == 1)
    spdlog::warn("Rejected {} from {} ({}): {}; ignored ({} rejected so far)", what,
                 peer.camera_id.empty() ? peer.address : peer.camera_id, peer.address, why,
                 counters_.rejected_values);
}

void EditorCore::onMessage(PeerId id, const v1::Envelope& env, std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  auto it = peers_.find(id);
  if (it == peers_.end() || it->second.closing) return;
  Peer& peer = it->second;
  // Every message counts against the peer's budget, keep-alives and pings included: one
  // connection must not be able to keep the io thread busy for the others.
  if (const auto verdict = peer.flood.admit(env.ByteSizeLong() + 4, now_us);
      verdict != FloodLimit::Verdict::Ok)
    return floodClose(id, peer, peer.flood.describe(verdict));
  using B = v1::Envelope::BodyCase;
  const B body = env.body_case();
  const bool worker = peer.role == Role::Worker, handheld = peer.role == Role::Handheld;
  switch (body) {
    case B::BODY_NOT_SET:  // keep-alive
      return;
    case B::kClockPing: {
      v1::Envelope pong;
      auto* p = pong.mutable_clock_pong();
      p->set_id(env.clock_ping().id());
      p->set_t0_us(env.clock_ping().t0_us());
      p->set_t1_us(now_us);
      p->set_t2_us(now_us);
      ++counters_.clock_pongs;
      if (peer.link.send) peer.link.send(pong, false);
      return;
    }
    case B::kClockPong:
      return;  // the editor sends no pings of its own
    case B::kError:
      spdlog::warn("Connection {} from {} reports an error: {} ({})", id, peer.address,
                   env.error().message(), v1::Error::Code_Name(env.error().code()));
      return;
    case B::kWorkerHello:
      if (peer.role != Role::Unknown)
        return protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                             "second hello on one connection");
      if (!auth_.room_secret.empty() && !(peer.auth == Auth::Done && peer.auth_role == "worker"))
        return authFailure(id, peer,
                           "worker hello without authentication: this editor needs the room "
                           "secret (roomcast-worker --secret-file)",
                           true);
      if (peer.auth == Auth::Done && peer.auth_identity != env.worker_hello().camera_id())
        return authFailure(id, peer,
                           fmt::format("authenticated as '{}', hello for camera '{}'",
                                       peer.auth_identity, env.worker_hello().camera_id()));
      return handleWorkerHello(id, peer, env.worker_hello(), now_us);
    case B::kHandheldHello:
      if (peer.role != Role::Unknown)
        return protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                             "second hello on one connection");
      if (!(peer.auth == Auth::Done && peer.auth_role == "handheld"))
        return authFailure(id, peer,
                           "handheld hello without authentication: pair it first "
                           "(roomcast-handheld --pair CODE, the code is on the editor's "
                           "console and dashboard)",
                           true);
      if (peer.auth_identity != env.handheld_hello().device_id())
        return authFailure(id, peer,
                           fmt::format("authenticated as '{}', hello for device '{}'",
                                       peer.auth_identity, env.handheld_hello().device_id()));
      return handleHandheldHello(id, peer, env.handheld_hello(), now_us);
    case B::kTrackReport:
      if (!worker) break;
      return handleReport(peer, env.track_report(), now_us);
    case B::kFrame:
      if (!worker) break;
      return handleFrame(peer, env.frame(), now_us);
    case B::kCameraStatus: {
      if (!worker) break;
      const auto& st = env.camera_status();
      if (!st.camera_id().empty() && st.camera_id() != peer.camera_id)
        return rejectValue(peer, "camera status", "for another camera '" + st.camera_id() + "'");
      const auto* before = registry_.entry(peer.camera_id);
      const auto old_state = before && before->worker_status ? before->worker_status->state()
                                                             : v1::SOURCE_STATE_UNSPECIFIED;
      if (auto err = registry_.addStatus(peer.camera_id, st); !err.empty())
        return rejectValue(peer, "camera status", err);
      if (st.state() != old_state)
        spdlog::info("Camera {} source is {}{}", peer.camera_id,
                     v1::SourceState_Name(st.state()).substr(13),
                     st.reason().empty() ? "" : ": " + st.reason());
      return;
    }
    case B::kMotionVector:
      if (!handheld) break;
      ++counters_.motion_vectors;
      if (peer.mode == "face")
        return rejectValue(peer, "motion vector", "from a face-mode handheld");
      if (mouse_) {
        const auto result = mouse_->onMotion(id, env.motion_vector(), monotonicUs());
        if (result == input::MouseService::MotionResult::Rejected) ++counters_.rejected_values;
        flushHandheldStatus();
      }
      return;
    case B::kImuSample: {
      if (!handheld) break;
      const auto& m = env.imu_sample();
      // Accelerations beyond 50 g or rotation rates beyond 100 rad/s are no handheld's.
      for (float v : {m.ax(), m.ay(), m.az()})
        if (!std::isfinite(v) || std::fabs(v) > 500.0f)
          return rejectValue(peer, "IMU sample", "acceleration not finite or absurd");
      for (float v : {m.gx(), m.gy(), m.gz()})
        if (!std::isfinite(v) || std::fabs(v) > 100.0f)
          return rejectValue(peer, "IMU sample", "rotation rate not finite or absurd");
      return;  // accepted; the pointer uses motion vectors only
    }
    case B::kFaceObservation: {
      if (!handheld) break;
      const auto& f = env.face_observation();
      for (float v : {f.x_px(), f.y_px(), f.width_px(), f.height_px()})
        if (!std::isfinite(v) || std::fabs(v) > 100000.0f)
          return rejectValue(peer, "face observation", "position or size not finite or absurd");
      if (!std::isfinite(f.angle_deg()) || !std::isfinite(f.roll_deg()) ||
          std::fabs(f.angle_deg()) > 360.0f || std::fabs(f.roll_deg()) > 360.0f)
        return rejectValue(peer, "face observation", "angle not finite or absurd");
      ++peer.faces;
      peer.last_face = f;
      peer.last_face_us = now_us;
      return;
    }
    case B::kAuthResponse:
      return handleAuth(id, peer, env.auth_response());
    case B::kPairRequest:
      return handlePair(id, peer, env.pair_request(), now_us);
    default:
      return protocolError(
          id, peer, v1::Error::ERROR_UNEXPECTED,
          fmt::format("{} goes from the editor to peers, not back", bodyName(body)));
  }
  protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                fmt::format("{} before {}", bodyName(body),
                            peer.role == Role::Unknown ? "a hello" : "the right hello"));
}

void EditorCore::authFailure(PeerId id, Peer& peer, const std::string& message,
                             bool unauthenticated) {
  ++(unauthenticated ? counters_.unauthenticated : counters_.auth_failures);
  spdlog::warn("Refused connection {} from {}{}: {}; closed", id, peer.address,
               peer.auth_identity.empty() ? "" : " (" + peer.auth_identity + ")", message);
  v1::Envelope env;
  env.mutable_error()->set_code(v1::Error::ERROR_AUTH);
  env.mutable_error()->set_message(message);
  if (peer.link.send) peer.link.send(env, false);
  peer.closing = true;
  if (peer.link.close) peer.link.close(message);
}

void EditorCore::handleAuth(PeerId id, Peer& peer, const v1::AuthResponse& a) {
  if (peer.role != Role::Unknown || peer.auth == Auth::Done)
    return protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                         "AuthResponse after authentication");
  if (peer.auth == Auth::None) {
    // First message: who the peer claims to be and its nonce; the editor proves itself.
    if (!a.mac().empty())
      return authFailure(id, peer, "AuthResponse with a proof before the challenge");
    if (a.counter_nonce().size() != kAuthNonceBytes)
      return authFailure(id, peer,
                         fmt::format("counter_nonce must be {} bytes, got {}", kAuthNonceBytes,
                                     a.counter_nonce().size()));
    if (a.identity().empty() || a.identity().size() > 128)
      return authFailure(id, peer, "identity must have 1 to 128 bytes");
    std::string key;
    if (a.role() == "worker") {
      if (auth_.room_secret.empty())
        return authFailure(id, peer,
                           "this editor has no room secret (editor.secret_file): give it the "
                           "worker's key, or start the worker without --secret-file");
      if (!registry_.known(a.identity()))
        return authFailure(
            id, peer,
            fmt::format("camera '{}' is not in the room file {}", a.identity(), room_.file));
      key = auth_.room_secret;
    } else if (a.role() == "handheld") {
      const PairedDevice* d = auth_.devices ? auth_.devices->find(a.identity()) : nullptr;
      if (!d)
        return authFailure(id, peer,
                           fmt::format("handheld '{}' is not paired (or was revoked): pair it "
                                       "with roomcast-handheld --pair CODE",
                                       a.identity()));
      key = d->token;
    } else {
      return authFailure(id, peer, fmt::format("unknown role '{}'", a.role()));
    }
    peer.auth = Auth::Challenged;
    peer.auth_role = a.role();
    peer.auth_identity = a.identity();
    peer.auth_key = std::move(key);
    peer.counter_nonce = a.counter_nonce();
    peer.nonce = randomBytes(kAuthNonceBytes);
    v1::Envelope env;
    auto* ch = env.mutable_auth_challenge();
    ch->set_nonce(peer.nonce);
    ch->set_mac(editorAuthMac(peer.auth_key, peer.auth_identity, peer.counter_nonce, peer.nonce));
    ch->set_realm(room_.name);
    if (peer.link.send) peer.link.send(env, false);
    return;
  }
  // Second message: the peer's proof over the editor's nonce.
  if (a.role() != peer.auth_role || a.identity() != peer.auth_identity)
    return authFailure(id, peer, "role or identity changed during authentication");
  if (!constantTimeEqual(a.mac(), clientAuthMac(peer.auth_key, peer.auth_role, peer.auth_identity,
                                                peer.nonce, peer.counter_nonce)))
    return authFailure(id, peer,
                       peer.auth_role == "worker"
                           ? "wrong proof: the worker's key is not the room secret"
                           : "wrong proof: the handheld's token does not match (pair again)");
  peer.auth = Auth::Done;
  peer.auth_key.clear();
  ++counters_.auth_ok;
  spdlog::info("{} {} from {} authenticated; waiting for its hello",
               peer.auth_role == "worker" ? "Worker" : "Handheld", peer.auth_identity,
               peer.address);
}

void EditorCore::refreshPairingCode(std::int64_t now_us) {
  if (!auth_.devices) return;
  if (now_us < pairing_locked_until_us_) return;
  if (!pairing_code_.empty() && now_us < pairing_expires_us_) return;
  if (pairing_locked_until_us_ != 0) {
    pairing_locked_until_us_ = 0;
    pairing_failures_ = 0;
  }
  pairing_code_ = randomDigits(6);
  pairing_expires_us_ = now_us + static_cast<std::int64_t>(room_.editor.pairing_code_s * 1e6);
  spdlog::info(
      "Pairing code {} for handhelds, valid {:.0f} s: roomcast-handheld --pair {} "
      "--editor HOST:{}",
      pairing_code_, room_.editor.pairing_code_s, pairing_code_, room_.editor.listen_port);
}

std::string EditorCore::pairingCode(std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  refreshPairingCode(now_us);
  return now_us < pairing_locked_until_us_ ? std::string() : pairing_code_;
}

void EditorCore::handlePair(PeerId id, Peer& peer, const v1::PairRequest& r, std::int64_t now_us) {
  if (peer.role != Role::Unknown || peer.auth != Auth::None)
    return protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                         "PairRequest after authentication began");
  auto refuse = [&](v1::Error::Code code, const std::string& why) {
    v1::Envelope env;
    env.mutable_pair_response()->set_ok(false);
    env.mutable_pair_response()->set_message(why);
    if (peer.link.send) peer.link.send(env, false);
    ++counters_.pairing_failures;
    spdlog::warn("Pairing refused for connection {} from {} (device '{}'): {}; closed", id,
                 peer.address, PairedDevices::cleanName(r.device_id()), why);
    v1::Envelope err;
    err.mutable_error()->set_code(code);
    err.mutable_error()->set_message(why);
    if (peer.link.send) peer.link.send(err, false);
    peer.closing = true;
    if (peer.link.close) peer.link.close(why);
  };
  if (!auth_.devices) return refuse(v1::Error::ERROR_AUTH, "this editor does not pair handhelds");
  if (now_us < pairing_locked_until_us_)
    return refuse(v1::Error::ERROR_RATE_LIMIT,
                  fmt::format("too many wrong pairing codes: pairing paused for {:.0f} s more",
                              static_cast<double>(pairing_locked_until_us_ - now_us) * 1e-6));
  if (auto err = PairedDevices::checkId(r.device_id()); !err.empty())
    return refuse(v1::Error::ERROR_BAD_VALUE, err);
  refreshPairingCode(now_us);
  if (r.code().size() != 6 || !constantTimeEqual(r.code(), pairing_code_)) {
    if (++pairing_failures_ >= room_.editor.pairing_max_failures) {
      pairing_locked_until_us_ =
          now_us + static_cast<std::int64_t>(room_.editor.pairing_lockout_s * 1e6);
      pairing_code_.clear();
      spdlog::warn("{} wrong pairing codes: pairing paused for {:.0f} s, then a new code",
                   pairing_failures_, room_.editor.pairing_lockout_s);
    }
    return refuse(v1::Error::ERROR_AUTH, "wrong or expired pairing code");
  }
  PairedDevice d;
  d.id = r.device_id();
  d.name = r.name().empty() ? r.device_id() : r.name();
  d.token = randomBytes(kAuthNonceBytes);
  d.paired_unix_s = wallTimeUs() / 1'000'000;
  try {
    auth_.devices->add(d);
  } catch (const std::exception& e) {
    spdlog::error("Cannot save the paired handheld {}: {}", d.id, e.what());
    return refuse(v1::Error::ERROR_UNEXPECTED, "the editor cannot save the pairing");
  }
  ++counters_.pairings;
  pairing_failures_ = 0;
  pairing_code_.clear();  // one code pairs one device
  v1::Envelope env;
  auto* resp = env.mutable_pair_response();
  resp->set_ok(true);
  resp->set_token(d.token);
  resp->set_message("paired with room " + room_.name);
  if (peer.link.send) peer.link.send(env, false);
  spdlog::info("Paired handheld {} ({}) from {}, saved in {}; it authenticates next", d.id,
               PairedDevices::cleanName(d.name), peer.address, auth_.devices->path());
  refreshPairingCode(now_us);
}

void EditorCore::closeRevokedHandhelds() {
  for (auto& [pid, peer] : peers_) {
    if (peer.closing || peer.auth_role != "handheld" || peer.auth == Auth::None) continue;
    if (auth_.devices && auth_.devices->find(peer.auth_identity)) continue;
    authFailure(pid, peer, fmt::format("handheld '{}' was revoked", peer.auth_identity));
  }
}

bool EditorCore::revokeHandheld(const std::string& id, std::int64_t /*now_us*/) {
  std::lock_guard lock(mutex_);
  if (!auth_.devices) return false;
  bool ok = false;
  try {
    ok = auth_.devices->revoke(id);
  } catch (const std::exception& e) {
    spdlog::error("Cannot revoke handheld {}: {}", id, e.what());
    return false;
  }
  if (ok) {
    spdlog::info("Revoked handheld {}; its session (if any) is closed", id);
    closeRevokedHandhelds();
    flushHandheldStatus();
  }
  return ok;
}

v1::WorkerConfig EditorCore::workerConfig(const std::string& camera_id) const {
  v1::WorkerConfig cfg;
  cfg.set_camera_id(camera_id);
  cfg.set_calibration_yaml(calibration_yaml_.at(camera_id));
  *cfg.mutable_tracker() = trackerParams(room_.tracker);
  const auto own = camera_target_models_.find(camera_id);
  for (const auto& m : own != camera_target_models_.end() ? own->second : models_)
    *cfg.add_models() = m;
  cfg.set_thumbnail_width_px(static_cast<std::uint32_t>(room_.output.thumbnail_width_px));
  cfg.set_thumbnail_fps(static_cast<float>(room_.output.thumbnail_fps));
  cfg.set_jpeg_quality(static_cast<std::uint32_t>(room_.output.jpeg_quality));
  cfg.set_report_hypotheses(5);
  return cfg;
}

void EditorCore::setCameraTargetModels(
    std::map<std::string, std::vector<v1::TargetModel>> per_camera) {
  std::lock_guard lock(mutex_);
  camera_target_models_ = std::move(per_camera);
}

void EditorCore::handleWorkerHello(PeerId id, Peer& peer, const v1::WorkerHello& hello,
                                   std::int64_t now_us) {
  if (hello.protocol_version() > 1)
    return protocolError(
        id, peer, v1::Error::ERROR_UNEXPECTED,
        fmt::format("protocol version {} (this editor speaks 1)", hello.protocol_version()));
  if (!registry_.known(hello.camera_id()))
    return protocolError(
        id, peer, v1::Error::ERROR_UNKNOWN_CAMERA,
        fmt::format("camera '{}' is not in the room file {}", hello.camera_id(), room_.file));
  if (auto err = registry_.connect(hello, now_us); !err.empty())
    return protocolError(id, peer, v1::Error::ERROR_BAD_VALUE, "worker refused: " + err);
  peer.role = Role::Worker;
  peer.camera_id = hello.camera_id();
  worker_of_camera_[peer.camera_id] = id;
  v1::Envelope env;
  *env.mutable_worker_config() = workerConfig(peer.camera_id);
  peer.link.send(env, false);
  spdlog::info("Worker for {} connected from {} ({}x{} at {:.0f} fps, {}{}): config sent",
               peer.camera_id, peer.address, hello.width_px(), hello.height_px(), hello.fps(),
               hello.source_uri(), hello.jpeg_passthrough() ? ", JPEG passthrough" : "");
  if (models_.empty() && !warned_no_models_) {
    warned_no_models_ = true;
    spdlog::warn(
        "No target models (tracker.models is not set): workers cannot track; enrol the "
        "person with roomcast-enroll and name the file in the room file");
  }
  direct(now_us);
  updateStreamControl();
}

void EditorCore::handleHandheldHello(PeerId id, Peer& peer, const v1::HandheldHello& hello,
                                     std::int64_t /*now_us*/) {
  if (hello.device_id().empty() || hello.device_id().size() > 128 || hello.name().size() > 256 ||
      !std::isfinite(hello.fps()) || hello.fps() < 0 || hello.fps() > 1000)
    return protocolError(id, peer, v1::Error::ERROR_BAD_VALUE, "handheld hello with bad values");
  const std::string mode = hello.mode().empty() ? "mouse" : hello.mode();
  if (mode != "mouse" && mode != "rotation" && mode != "face")
    return protocolError(id, peer, v1::Error::ERROR_BAD_VALUE,
                         "handheld hello with unknown mode '" + mode.substr(0, 32) + "'");
  peer.role = Role::Handheld;
  peer.name = hello.name().empty() ? hello.device_id() : hello.name();
  peer.mode = mode;
  v1::Envelope env;
  if (mode == "face") {
    // It reports faces, never motion: it must not hold (or queue for) the pointer.
    auto* st = env.mutable_handheld_status();
    st->set_state(v1::HandheldStatus::STATE_WAITING);
    st->set_message(
        "face mode: face observations are shown in /api/state; the pointer is not moved");
    st->set_injector(mouse_ ? mouse_->injectorName() : "none");
    peer.link.send(env, false);
    spdlog::info("Handheld {} ({}, mode face) connected from {}: reports faces", peer.name,
                 hello.device_id(), peer.address);
    return;
  }
  if (!mouse_) {
    auto* st = env.mutable_handheld_status();
    st->set_state(v1::HandheldStatus::STATE_REFUSED);
    st->set_message("this editor has no mouse service");
    st->set_injector("none");
    peer.link.send(env, false);
    spdlog::warn("Refused handheld {} from {}: no mouse service", peer.name, peer.address);
    return;
  }
  *env.mutable_handheld_status() = mouse_->registerSession(id, peer.name, hello.fps());
  peer.link.send(env, false);
  spdlog::info("Handheld {} ({}, mode {}) connected from {}: {}", peer.name, hello.device_id(),
               mode, peer.address,
               env.handheld_status().state() == v1::HandheldStatus::STATE_CONTROLLING
                   ? "controls the pointer"
                   : "waits for the pointer");
  flushHandheldStatus();
}

void EditorCore::flushHandheldStatus() {
  auto pending = std::move(pending_handheld_status_);
  pending_handheld_status_.clear();
  for (auto& [sid, status] : pending) {
    auto it = peers_.find(sid);
    if (it == peers_.end() || it->second.closing) continue;
    v1::Envelope env;
    *env.mutable_handheld_status() = status;
    it->second.link.send(env, false);
    spdlog::info(
        "Handheld {} now {}", it->second.name,
        status.state() == v1::HandheldStatus::STATE_CONTROLLING ? "controls the pointer" : "waits");
  }
}

void EditorCore::handleReport(Peer& peer, const v1::TrackReport& report, std::int64_t now_us) {
  if (!report.camera_id().empty() && report.camera_id() != peer.camera_id)
    return rejectValue(peer, "report", "for another camera '" + report.camera_id() + "'");
  const CameraEntry* e = registry_.entry(peer.camera_id);
  const auto old_status = e && e->latest() ? e->latest()->status() : v1::TRACK_STATUS_UNSPECIFIED;
  if (auto err = registry_.addReport(peer.camera_id, report, now_us); !err.empty())
    return rejectValue(peer, "report", err);
  if (outputs_.report) outputs_.report(*registry_.entry(peer.camera_id)->latest());
  if (report.status() != old_status)
    spdlog::debug("Camera {} is {} (front rho {:.3f})", peer.camera_id, statusName(report.status()),
                  frontRho(report));
  direct(now_us);
  coordinate(report.capture_time_us(), now_us);
}

std::optional<cv::Rect2d> EditorCore::headFor(const std::string& camera_id,
                                              std::uint64_t seq) const {
  const CameraEntry* e = registry_.entry(camera_id);
  if (!e) return std::nullopt;
  for (auto it = e->history.rbegin(); it != e->history.rend(); ++it) {
    if (it->seq() != seq) continue;
    if (it->status() != v1::TRACK_STATUS_TRACKING) return std::nullopt;
    const auto& s = it->estimate();
    return cv::Rect2d(s.x_px() - s.hx_px(), s.y_px() - s.hy_px(), 2 * s.hx_px(), 2 * s.hy_px());
  }
  return std::nullopt;
}

void EditorCore::handleFrame(Peer& peer, const v1::Frame& frame, std::int64_t now_us) {
  if (!frame.camera_id().empty() && frame.camera_id() != peer.camera_id)
    return rejectValue(peer, "frame", "for another camera '" + frame.camera_id() + "'");
  if (auto err = registry_.addFrame(peer.camera_id, frame, now_us); !err.empty())
    return rejectValue(peer, "frame", err);
  const CameraEntry* e = registry_.entry(peer.camera_id);
  if (frame.kind() == v1::FRAME_KIND_HEAD_CROP) {
    if (!head_pose_) return;  // not asked for: counted by the registry, dropped
    HeadCrop c;
    c.camera_id = peer.camera_id;
    c.seq = frame.seq();
    c.capture_time_us = frame.capture_time_us();
    c.offset_x_px = static_cast<int>(frame.offset_x_px());
    c.offset_y_px = static_cast<int>(frame.offset_y_px());
    c.full_width_px = static_cast<int>(frame.full_width_px());
    c.full_height_px = static_cast<int>(frame.full_height_px());
    c.jpeg = std::make_shared<const std::string>(frame.jpeg());
    if (const auto h = headFor(peer.camera_id, frame.seq()))
      c.head_px = cv::Point2d(h->x + h->width / 2, h->y + h->height / 2);
    for (const auto& id : registry_.ids()) {
      const CameraEntry* o = registry_.entry(id);
      if (o && o->connected && o->latest() && o->latest()->status() == v1::TRACK_STATUS_TRACKING) {
        HeadCrop::View& v = c.views[id];
        v.best_view = o->latest()->best_view();
        for (const auto& sc : o->latest()->scores())
          if (sc.view() == "front") v.front_rho = sc.rho_smoothed();
      }
    }
    head_pose_->offer(std::move(c));
    return;
  }
  if (frame.kind() == v1::FRAME_KIND_THUMBNAIL) {
    if (outputs_.camera_thumbnail) outputs_.camera_thumbnail(peer.camera_id, *e->thumbnail);
    return;
  }
  if (outputs_.camera_full) outputs_.camera_full(peer.camera_id, *e->full);
  const std::string& on_air = director_.onAir();
  if (peer.camera_id == on_air && programme_camera_ != on_air) {
    // Make before break: the new shot's first full frame is here, the old camera may stop.
    programme_camera_ = on_air;
    updateStreamControl();
  }
  if (peer.camera_id != programme_camera_) return;
  const std::int64_t t0 = monotonicUs();
  auto out =
      programme_.offer(peer.camera_id, *e->full, headFor(peer.camera_id, frame.seq()), now_us);
  if (!out) return;
  if (outputs_.programme) outputs_.programme(*out);
  programme_.noteSent(*out, now_us + (monotonicUs() - t0));
}

void EditorCore::direct(std::int64_t now_us) {
  std::vector<CameraView> views;
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    CameraView v;
    v.camera_id = id;
    const CameraState state = registry_.health(id, now_us).state;
    v.online = state != CameraState::Offline;
    v.degraded = state == CameraState::Degraded;
    if (const auto* r = e->latest()) {
      v.tracking = r->status() == v1::TRACK_STATUS_TRACKING;
      v.rho_front = frontRho(*r);
    }
    views.push_back(std::move(v));
  }
  director_clock_us_ = std::max(director_clock_us_, now_us);
  if (head_pose_) {
    applyHeadPose(now_us);
    chooseHeadPosePair();
  }
  auto cut = director_.update(director_clock_us_, views);
  if (!cut) return;
  spdlog::info("Cut {} -> {}: {}", cut->from.empty() ? "(none)" : cut->from, cut->to, cut->reason);
  // Make before break: the old camera keeps feeding the programme until the new one's first
  // full frame arrives, but only if it is feeding it now (connected, a recent full frame).
  const CameraEntry* feeding = registry_.entry(programme_camera_);
  if (!feeding || !feeding->connected || !feeding->full ||
      now_us - feeding->full->received_us > kHandoverMaxAgeUs)
    programme_camera_ = cut->to;
  if (outputs_.cut) outputs_.cut(*cut);
  updateStreamControl();
}

void EditorCore::coordinate(std::int64_t ref_us, std::int64_t now_us) {
  (void)now_us;
  const auto window_us = static_cast<std::int64_t>(room_.epipolar.pair_window_ms * 1e3);
  std::vector<TrackObservation> moment;
  for (const auto* r : registry_.momentAt(ref_us, window_us)) {
    TrackObservation o;
    o.camera_id = r->camera_id();  // the registry fills it when a worker leaves it empty
    o.capture_time_us = r->capture_time_us();
    o.status = r->status();
    o.x_px = r->estimate().x_px();
    o.y_px = r->estimate().y_px();
    o.hx_px = r->estimate().hx_px();
    o.hy_px = r->estimate().hy_px();
    moment.push_back(std::move(o));
  }
  for (auto& hint : coordinator_.update(ref_us, moment)) {
    Peer* p = workerPeer(hint.camera_id());
    if (!p) continue;
    v1::Envelope env;
    *env.mutable_reinit_hint() = hint;
    if (p->link.send(env, false)) {
      ++counters_.hints_sent;
      if (auto* e = registry_.entry(hint.camera_id())) ++e->counters.hints_sent;
    }
  }
}

EditorCore::Peer* EditorCore::workerPeer(const std::string& camera_id) {
  auto it = worker_of_camera_.find(camera_id);
  if (it == worker_of_camera_.end()) return nullptr;
  auto p = peers_.find(it->second);
  return p == peers_.end() || p->second.closing ? nullptr : &p->second;
}

void EditorCore::chooseHeadPosePair() {
  std::vector<std::pair<double, std::string>> tracking;  // front rho, camera
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    const auto* r = e ? e->latest() : nullptr;
    if (!r || !e->connected || r->status() != v1::TRACK_STATUS_TRACKING) continue;
    if (!camera_models_.count(id)) continue;
    tracking.emplace_back(frontRho(*r), id);
  }
  const std::array<std::string, 2> pair = editor::chooseHeadPosePair(head_pair_, tracking);
  if (pair == head_pair_) return;
  if (pair[0].empty())
    spdlog::info("Head pose: fewer than two calibrated cameras track; head crops off");
  else
    spdlog::info("Head pose: head crops from {} and {} (the best tracking cameras)", pair[0],
                 pair[1]);
  head_pair_ = pair;
  head_pose_->setPair(pair[0], pair[1]);
  updateStreamControl();
}

void EditorCore::applyHeadPose(std::int64_t now_us) {
  const HeadPoseSnapshot s = head_pose_->snapshot();
  const double age_s = static_cast<double>(now_us - s.capture_time_us) * 1e-6;
  const bool current =
      s.has_pose && s.reliable && age_s <= room_.headpose.max_age_s && s.pair == head_pair_;
  if (current != head_pose_current_) {
    head_pose_current_ = current;
    if (current)
      spdlog::info("Head pose: reliable (cameras {}, {}); yaw {:.0f} deg, reliability {:.2f}",
                   s.pair[0], s.pair[1], s.yaw_deg, s.reliability);
    else
      spdlog::info("Head pose: none current ({}); the director scores rho alone", s.status);
  }
  if (s.counters.poses_rejected > head_pose_rejected_logged_) {
    spdlog::warn(
        "Head pose: {} absurd pose(s) rejected (not finite, outside the room or too "
        "fast); {} in all",
        s.counters.poses_rejected - head_pose_rejected_logged_, s.counters.poses_rejected);
    head_pose_rejected_logged_ = s.counters.poses_rejected;
  }
  director_.setFaceAngles(current ? s.face_angle_deg : std::map<std::string, double>{});
}

nlohmann::json EditorCore::headPoseJson(std::int64_t now_us) const {
  using nlohmann::json;
  json j;
  j["enabled"] = head_pose_ != nullptr;
  if (!head_pose_) return j;
  const HeadPoseSnapshot s = head_pose_->snapshot();
  auto vec = [](const cv::Vec3d& v) {
    return json::array(
        {std::round(v[0] * 1e4) / 1e4, std::round(v[1] * 1e4) / 1e4, std::round(v[2] * 1e4) / 1e4});
  };
  j["pair"] = json::array({head_pair_[0], head_pair_[1]});
  j["status"] = s.status;
  j["current"] = head_pose_current_;
  j["reliable"] = s.reliable;
  j["reliability"] = s.reliability;
  if (!s.reliable && !s.why_lost.empty()) j["why_lost"] = s.why_lost;
  j["ms"] = s.ms;
  if (s.has_pose) {
    j["age_s"] = static_cast<double>(now_us - s.capture_time_us) * 1e-6;
    j["capture_time_us"] = s.capture_time_us;
    j["position_m"] = vec(s.position_m);
    j["forward"] = vec(s.forward);
    j["right"] = vec(s.right);
    j["up"] = vec(s.up);
    j["yaw_deg"] = s.yaw_deg;
    j["pitch_deg"] = s.pitch_deg;
    json angles = json::object();
    for (const auto& [id, a] : s.face_angle_deg) angles[id] = std::round(a * 10) / 10;
    j["face_angle_deg"] = angles;
  }
  if (!s.last_error.empty()) j["last_acquisition_error"] = s.last_error;
  const auto& n = s.counters;
  j["counters"] = {{"crops", n.crops},
                   {"crops_dropped", n.crops_dropped},
                   {"crops_rejected", n.crops_rejected},
                   {"pairs", n.pairs},
                   {"acquisitions", n.acquisitions},
                   {"acquisition_failures", n.acquisition_failures},
                   {"reliable", n.reliable},
                   {"lost", n.lost},
                   {"poses_rejected", n.poses_rejected},
                   {"recoveries", n.recoveries},
                   {"pair_changes", n.pair_changes}};
  return j;
}

void EditorCore::updateStreamControl() {
  const std::string& on_air = director_.onAir();
  for (auto& [cam, pid] : worker_of_camera_) {
    auto it = peers_.find(pid);
    if (it == peers_.end() || it->second.closing) continue;
    Peer& peer = it->second;
    const int viewers = outputs_.viewers ? outputs_.viewers(cam) : 0;
    const char* reason = "idle";
    bool want = false;
    if (cam == on_air) {
      want = true;
      reason = "on air";
    } else if (cam == programme_camera_) {
      want = true;
      reason = "handover";  // until the new on-air camera's first full frame arrives
    } else if (viewers > 0) {
      want = true;
      reason = "viewer";
    }
    const bool crops = head_pose_ && (cam == head_pair_[0] || cam == head_pair_[1]);
    if (peer.full_frames_sent && *peer.full_frames_sent == want && peer.head_crops_sent &&
        *peer.head_crops_sent == crops)
      continue;
    v1::Envelope env;
    auto* sc = env.mutable_stream_control();
    sc->set_full_frames(want);
    sc->set_max_fps(cam == on_air ? static_cast<float>(room_.output.programme_fps) : 0.0f);
    sc->set_reason(crops && !want ? "head pose" : reason);
    sc->set_head_crops(crops);
    if (crops) {
      sc->set_head_crop_fps(static_cast<float>(room_.headpose.crop_fps));
      sc->set_head_crop_scale(static_cast<float>(room_.headpose.crop_scale));
    }
    if (peer.link.send(env, false)) {
      peer.full_frames_sent = want;
      peer.head_crops_sent = crops;
      ++counters_.stream_controls;
      spdlog::debug("Camera {}: full frames {} ({})", cam, want ? "on" : "off", reason);
    }
  }
}

void EditorCore::onClose(PeerId id, const std::string& reason, std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  auto it = peers_.find(id);
  if (it == peers_.end()) return;
  Peer peer = std::move(it->second);
  peers_.erase(it);
  if (peer.auth == Auth::Challenged && !peer.closing) {
    // The client hung up on the editor's proof: its key differs from ours.
    ++counters_.auth_failures;
    spdlog::warn(
        "Connection {} from {} ({} {}) left during authentication ({}): its key "
        "differs from this editor's",
        id, peer.address, peer.auth_role, peer.auth_identity, reason);
  }
  if (peer.link.bytes_in) {
    const std::uint64_t total = peer.link.bytes_in();
    counters_.ingress_bytes += total - std::min(total, peer_bytes_[id]);
  }
  peer_bytes_.erase(id);
  if (peer.role == Role::Worker) {
    worker_of_camera_.erase(peer.camera_id);
    registry_.disconnect(peer.camera_id, reason);
    spdlog::warn("Worker for {} disconnected ({}): camera offline until it reconnects",
                 peer.camera_id, reason);
    if (programme_camera_ == peer.camera_id) programme_camera_ = director_.onAir();
    direct(now_us);
    updateStreamControl();
  } else if (peer.role == Role::Handheld) {
    spdlog::info("Handheld {} disconnected ({})", peer.name, reason);
    if (mouse_ && peer.mode != "face") {
      mouse_->unregisterSession(id);
      flushHandheldStatus();
    }
  }
}

void EditorCore::viewersChanged(std::int64_t /*now_us*/) {
  std::lock_guard lock(mutex_);
  updateStreamControl();
}

void EditorCore::tick(std::int64_t now_us) {
  std::lock_guard lock(mutex_);
  const auto handshake_us = static_cast<std::int64_t>(room_.editor.handshake_timeout_s * 1e6);
  for (auto& [id, peer] : peers_) {
    if (peer.role == Role::Unknown && !peer.closing && now_us - peer.connected_us > handshake_us) {
      ++counters_.handshake_timeouts;
      protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                    fmt::format("no hello (authentication included) within {:.1f} s",
                                room_.editor.handshake_timeout_s));
    }
  }
  if (auth_.devices) {
    refreshPairingCode(now_us);
    if (now_us >= next_devices_check_us_) {  // another process may have revoked a device
      next_devices_check_us_ = now_us + 1'000'000;
      std::string error;
      if (auth_.devices->reloadIfChanged(error)) {
        spdlog::info("Paired handhelds reloaded from {}: {} devices", auth_.devices->path(),
                     auth_.devices->list().size());
        closeRevokedHandhelds();
      } else if (!error.empty()) {
        spdlog::warn("Cannot reload the paired handhelds: {}; keeping the previous list", error);
      }
    }
  }
  direct(now_us);  // a silent camera becomes offline, and the director reacts
  if (mouse_) {
    mouse_->tick(monotonicUs());
    flushHandheldStatus();
  }
  // Ingress bytes: accumulate every peer's growth since the last tick.
  for (auto& [id, peer] : peers_) {
    if (!peer.link.bytes_in) continue;
    const std::uint64_t total = peer.link.bytes_in();
    std::uint64_t& seen = peer_bytes_[id];
    counters_.ingress_bytes += total - std::min(total, seen);
    seen = total;
  }
  ingress_samples_.emplace_back(now_us, counters_.ingress_bytes);
  while (ingress_samples_.size() > 2 &&
         now_us - ingress_samples_.front().first > static_cast<std::int64_t>(kIngressWindowS * 1e6))
    ingress_samples_.pop_front();
  if (now_us >= next_history_us_) {
    next_history_us_ = now_us + static_cast<std::int64_t>(1e6 / kHistoryHz);
    for (const auto& cam : registry_.ids()) {
      const auto* r = registry_.entry(cam)->latest();
      const bool live = registry_.entry(cam)->connected && r;
      auto& h = rho_history_[cam];
      h.emplace_back(now_us, live ? static_cast<float>(frontRho(*r)) : -1.0f);
      while (!h.empty() && now_us - h.front().first > static_cast<std::int64_t>(kHistoryS * 1e6))
        h.pop_front();
    }
  }
}

std::string EditorCore::onAir() const {
  std::lock_guard lock(mutex_);
  return director_.onAir();
}

std::vector<Cut> EditorCore::cuts() const {
  std::lock_guard lock(mutex_);
  return director_.cuts();
}

EditorCounters EditorCore::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

double EditorCore::latencyMsPercentile(double p) const {
  std::lock_guard lock(mutex_);
  return programme_.latencyMsPercentile(p);
}

std::uint64_t EditorCore::programmeFrames() const {
  std::lock_guard lock(mutex_);
  return programme_.framesOut();
}

double EditorCore::ingressBytesPerS() const {
  std::lock_guard lock(mutex_);
  if (ingress_samples_.size() < 2) return 0;
  const auto& a = ingress_samples_.front();
  const auto& b = ingress_samples_.back();
  if (b.first <= a.first) return 0;
  return static_cast<double>(b.second - a.second) * 1e6 / static_cast<double>(b.first - a.first);
}

std::vector<EditorCore::CameraMetrics> EditorCore::cameraMetrics(std::int64_t now_us) const {
  std::lock_guard lock(mutex_);
  std::vector<CameraMetrics> out;
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    const CameraHealth h = registry_.health(id, now_us);
    CameraMetrics m;
    m.id = id;
    m.state = h.state;
    m.counters = e->counters;
    m.fps = h.fps;
    if (auto w = worker_of_camera_.find(id); w != worker_of_camera_.end())
      if (auto p = peers_.find(w->second); p != peers_.end())
        m.full_frames = p->second.full_frames_sent.value_or(false);
    if (const auto* r = e->latest()) {
      m.rho_front = frontRho(*r);
      m.status = r->status();
    }
    out.push_back(std::move(m));
  }
  return out;
}

nlohmann::json EditorCore::stateJson(std::int64_t now_us) const {
  std::lock_guard lock(mutex_);
  using nlohmann::json;
  json state;
  state["room"] = room_.name;
  state["time_us"] = now_us;
  state["on_air"] = director_.onAir();
  state["programme_camera"] = programme_camera_;
  state["wide_camera"] = director_.wideCamera();
  state["shot_s"] = director_.onAir().empty()
                        ? 0.0
                        : static_cast<double>(director_clock_us_ - director_.shotStartUs()) * 1e-6;
  state["models"] = json::array();
  for (const auto& m : models_) state["models"].push_back(m.view());
  json cams = json::array();
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    const CameraHealth h = registry_.health(id, now_us);
    json c;
    c["id"] = id;
    c["status"] = toString(h.state);
    c["reason"] = h.reason;
    c["fps"] = std::round(h.fps * 10) / 10;
    c["report_age_s"] = h.report_age_s;
    c["delay_ms"] = h.delay_ms_p50;
    c["on_air"] = id == director_.onAir();
    c["viewers"] = outputs_.viewers ? outputs_.viewers(id) : 0;
    bool full = false;
    if (auto w = worker_of_camera_.find(id); w != worker_of_camera_.end())
      if (auto p = peers_.find(w->second); p != peers_.end())
        full = p->second.full_frames_sent.value_or(false);
    c["full_frames"] = full;
    if (e->hello) {
      c["width"] = e->hello->width_px();
      c["height"] = e->hello->height_px();
      c["source"] = e->hello->source_uri();
      c["hostname"] = e->hello->hostname();
    }
    json rho = json::object(), rho_s = json::object();
    if (const auto* r = e->latest()) {
      c["track_status"] = statusName(r->status());
      c["seq"] = r->seq();
      c["capture_time_us"] = r->capture_time_us();
      c["best_view"] = r->best_view();
      c["found_fraction"] = r->found_fraction();
      c["processing_ms"] = r->processing_ms();
      c["hint_applied"] = r->hint_applied();
      const auto& s = r->estimate();
      c["estimate"] = {{"x", s.x_px()}, {"y", s.y_px()}, {"hx", s.hx_px()}, {"hy", s.hy_px()}};
      for (const auto& sc : r->scores()) {
        rho[sc.view()] = sc.rho();
        rho_s[sc.view()] = sc.rho_smoothed();
      }
      c["frames_dropped"] = r->frames_dropped();
    } else {
      c["track_status"] = "none";
    }
    c["rho"] = rho;
    c["rho_smoothed"] = rho_s;
    c["thumbnail_age_s"] =
        e->thumbnail ? static_cast<double>(now_us - e->thumbnail->received_us) * 1e-6 : -1.0;
    c["counters"] = {{"reports", e->counters.reports},
                     {"rejected", e->counters.reports_rejected + e->counters.frames_rejected},
                     {"thumbnails", e->counters.thumbnails},
                     {"full_frames", e->counters.full_frames},
                     {"head_crops", e->counters.head_crops},
                     {"hints", e->counters.hints_sent},
                     {"connects", e->counters.connects}};
    json hist = json::array();
    if (auto it = rho_history_.find(id); it != rho_history_.end())
      for (const auto& [t, v] : it->second)
        hist.push_back({std::round(static_cast<double>(t - now_us) * 1e-4) / 100,
                        v < 0 ? json(nullptr) : json(v)});
    c["rho_history"] = hist;  // [[seconds relative to now, front rho or null], ...]
    cams.push_back(std::move(c));
  }
  state["cameras"] = std::move(cams);
  state["head_pose"] = headPoseJson(now_us);
  json cuts = json::array();
  const auto& all = director_.cuts();
  const std::size_t first = all.size() > 100 ? all.size() - 100 : 0;
  for (std::size_t i = first; i < all.size(); ++i) {
    const Cut& c = all[i];
    cuts.push_back({{"time_us", c.time_us},
                    {"age_s", static_cast<double>(now_us - c.time_us) * 1e-6},
                    {"from", c.from},
                    {"to", c.to},
                    {"reason", c.reason},
                    {"rho_from", c.rho_from},
                    {"rho_to", c.rho_to}});
  }
  state["cuts"] = std::move(cuts);
  state["cuts_total"] = all.size();
  state["programme"] = {{"frames", programme_.framesOut()},
                        {"skipped", programme_.framesSkipped()},
                        {"fps", room_.output.programme_fps},
                        {"reframe", room_.output.reframe},
                        {"latency_ms_p50", programme_.latencyMsPercentile(50)},
                        {"latency_ms_p99", programme_.latencyMsPercentile(99)}};
  double ingress = 0;
  if (ingress_samples_.size() >= 2 &&
      ingress_samples_.back().first > ingress_samples_.front().first)
    ingress =
        static_cast<double>(ingress_samples_.back().second - ingress_samples_.front().second) *
        1e6 / static_cast<double>(ingress_samples_.back().first - ingress_samples_.front().first);
  state["ingest"] = {
      {"bytes_in", counters_.ingress_bytes},   {"bytes_per_s", ingress},
      {"rejected", counters_.rejected_values}, {"protocol_errors", counters_.protocol_errors},
      {"hints_sent", counters_.hints_sent},    {"peers", peers_.size()},
      {"flood_closed", counters_.flood_closed}};
  state["handhelds"] = mouse_ ? mouse_->stateJson(monotonicUs()) : json(nullptr);
  json face_handhelds = json::array();
  for (const auto& [pid, p] : peers_) {
    if (p.closing || p.role != Role::Handheld || p.mode != "face") continue;
    json entry = {{"name", p.name}, {"device_id", p.auth_identity}, {"faces", p.faces}};
    if (p.last_face) {
      const auto& f = *p.last_face;
      entry["last"] = {{"x_px", f.x_px()},
                       {"y_px", f.y_px()},
                       {"width_px", f.width_px()},
                       {"height_px", f.height_px()},
                       {"angle_deg", f.angle_deg()},
                       {"roll_deg", f.roll_deg()},
                       {"age_s", static_cast<double>(now_us - p.last_face_us) * 1e-6}};
    }
    face_handhelds.push_back(std::move(entry));
  }
  state["face_handhelds"] = std::move(face_handhelds);
  json paired = json::array();
  if (auth_.devices)
    for (const auto& d : auth_.devices->list()) {
      bool connected = false;
      for (const auto& [pid, p] : peers_)
        if (!p.closing && p.role == Role::Handheld && p.auth_identity == d.id) connected = true;
      paired.push_back({{"id", d.id},
                        {"name", d.name},
                        {"paired_unix_s", d.paired_unix_s},
                        {"connected", connected}});
    }
  state["paired_handhelds"] = std::move(paired);
  const bool locked = now_us < pairing_locked_until_us_;
  state["pairing"] = {
      {"enabled", auth_.devices != nullptr},
      {"code", locked ? std::string() : pairing_code_},
      {"expires_in_s",
       locked || pairing_code_.empty()
           ? 0.0
           : std::max(0.0, static_cast<double>(pairing_expires_us_ - now_us) * 1e-6)},
      {"paused_s", locked ? static_cast<double>(pairing_locked_until_us_ - now_us) * 1e-6 : 0.0}};
  state["auth"] = {{"workers_need_secret", !auth_.room_secret.empty()},
                   {"ok", counters_.auth_ok},
                   {"failures", counters_.auth_failures},
                   {"unauthenticated", counters_.unauthenticated},
                   {"pairings", counters_.pairings},
                   {"pairing_failures", counters_.pairing_failures}};
  return state;
}

}  // namespace roomcast::editor

#include "roomcast/editor/handheld_handler.hpp"

#include <cmath>

#include <spdlog/spdlog.h>

#include "roomcast/common/log.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;

HandheldHandler::HandheldHandler(input::MouseService* mouse, PeerTable& peers,
                                 EditorCounters& counters)
    : mouse_(mouse), peers_(peers), counters_(counters) {
  if (mouse_) {
    // Called synchronously from inside MouseService calls, which the core makes with its
    // mutex held on its own thread: queue, and send after the call (flushStatus).
    mouse_->setStatusListener([this](input::SessionId id, const v1::HandheldStatus& status) {
      pending_status_.emplace_back(id, status);
    });
  }
}

HandheldHandler::~HandheldHandler() {
  if (mouse_) mouse_->setStatusListener({});
}

void HandheldHandler::onHello(PeerId id, Peer& peer, const v1::HandheldHello& hello) {
  if (hello.device_id().empty() || hello.device_id().size() > 128 || hello.name().size() > 256 ||
      !std::isfinite(hello.fps()) || hello.fps() < 0 || hello.fps() > 1000)
    return peers_.protocolError(id, peer, v1::Error::ERROR_BAD_VALUE,
                                "handheld hello with bad values");
  const std::string mode = hello.mode().empty() ? "mouse" : hello.mode();
  if (mode != "mouse" && mode != "rotation" && mode != "face")
    return peers_.protocolError(id, peer, v1::Error::ERROR_BAD_VALUE,
                                "handheld hello with unknown mode '" + mode.substr(0, 32) + "'");
  peer.role = PeerRole::Handheld;
  peer.name = printable(hello.name().empty() ? hello.device_id() : hello.name());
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
  flushStatus();
}

void HandheldHandler::onMotion(PeerId id, Peer& peer, const v1::MotionVector& motion,
                               EditorTime now) {
  ++counters_.motion_vectors;
  if (peer.mode == "face")
    return peers_.rejectValue(peer, "motion vector", "from a face-mode handheld");
  if (!mouse_) return;
  const auto result = mouse_->onMotion(id, motion, now.mono_us);
  if (result == input::MouseService::MotionResult::Rejected) ++counters_.rejected_values;
  flushStatus();
}

void HandheldHandler::onImu(Peer& peer, const v1::ImuSample& m) {
  // Accelerations beyond 50 g or rotation rates beyond 100 rad/s are no handheld's.
  for (float v : {m.ax(), m.ay(), m.az()})
    if (!std::isfinite(v) || std::fabs(v) > 500.0f)
      return peers_.rejectValue(peer, "IMU sample", "acceleration not finite or absurd");
  for (float v : {m.gx(), m.gy(), m.gz()})
    if (!std::isfinite(v) || std::fabs(v) > 100.0f)
      return peers_.rejectValue(peer, "IMU sample", "rotation rate not finite or absurd");
  // Accepted; the pointer uses motion vectors only.
}

void HandheldHandler::onFace(Peer& peer, const v1::FaceObservation& f, EditorTime now) {
  for (float v : {f.x_px(), f.y_px(), f.width_px(), f.height_px()})
    if (!std::isfinite(v) || std::fabs(v) > 100000.0f)
      return peers_.rejectValue(peer, "face observation", "position or size not finite or absurd");
  if (!std::isfinite(f.angle_deg()) || !std::isfinite(f.roll_deg()) ||
      std::fabs(f.angle_deg()) > 360.0f || std::fabs(f.roll_deg()) > 360.0f)
    return peers_.rejectValue(peer, "face observation", "angle not finite or absurd");
  ++peer.faces;
  peer.last_face = f;
  peer.last_face_mono_us = now.mono_us;
}

void HandheldHandler::onClose(PeerId id, const Peer& peer, const std::string& reason) {
  spdlog::info("Handheld {} disconnected ({})", peer.name, reason);
  if (mouse_ && peer.mode != "face") {
    mouse_->unregisterSession(id);
    flushStatus();
  }
}

void HandheldHandler::tick(EditorTime now) {
  if (!mouse_) return;
  mouse_->tick(now.mono_us);
  flushStatus();
}

void HandheldHandler::flushStatus() {
  auto pending = std::move(pending_status_);
  pending_status_.clear();
  for (auto& [sid, status] : pending) {
    Peer* p = peers_.find(sid);
    if (!p || p->closing) continue;
    v1::Envelope env;
    *env.mutable_handheld_status() = status;
    p->link.send(env, false);
    spdlog::info(
        "Handheld {} now {}", p->name,
        status.state() == v1::HandheldStatus::STATE_CONTROLLING ? "controls the pointer" : "waits");
  }
}

}  // namespace roomcast::editor

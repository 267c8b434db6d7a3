#pragma once
// A fake connection for EditorCore's unit tests: link() hands the core a PeerLink whose send
// always succeeds and records the envelope in `sent`, whose close records the reason in
// `closed`, and which has no bytes_in (the core then counts no wire bytes). The peer must
// outlive the core's use of the link. Single-threaded, like the tests that use it.
// Also the messages and the room every editor test starts from: the example classroom, a
// worker's hello and a track report; and the time the tests drive the core with.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "roomcast/common/protocol.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/editor_core.hpp"

namespace fake {

// Both of the editor's clocks at `t` (the tests run wall and monotonic time together).
inline roomcast::editor::EditorTime at(std::int64_t t) {
  return {t, t};
}

// The example room (config/classroom.yaml of the source tree).
inline roomcast::RoomConfig classroom() {
  return roomcast::loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
}

// A worker's hello for camera `cam`: this build's protocol version, 640x480 at 30 fps.
inline roomcast::v1::Envelope workerHello(const std::string& cam) {
  roomcast::v1::Envelope e;
  auto* h = e.mutable_worker_hello();
  h->set_protocol_version(roomcast::kProtocolVersion);
  h->set_camera_id(cam);
  h->set_width_px(640);
  h->set_height_px(480);
  h->set_fps(30);
  return e;
}

// A track report of a 640x480 camera: status `st`, the estimate at (x, y) with half axes
// 20 x 26 px, one score (front, `rho`).
inline roomcast::v1::Envelope trackReport(const std::string& cam, std::uint64_t seq, std::int64_t t,
                                          roomcast::v1::TrackStatus st, double rho, double x = 320,
                                          double y = 200) {
  roomcast::v1::Envelope e;
  auto* r = e.mutable_track_report();
  r->set_camera_id(cam);
  r->set_seq(seq);
  r->set_capture_time_us(t);
  r->set_status(st);
  r->set_width_px(640);
  r->set_height_px(480);
  r->mutable_estimate()->set_x_px(static_cast<float>(x));
  r->mutable_estimate()->set_y_px(static_cast<float>(y));
  r->mutable_estimate()->set_hx_px(20);
  r->mutable_estimate()->set_hy_px(26);
  auto* s = r->add_scores();
  s->set_view("front");
  s->set_rho(static_cast<float>(rho));
  return e;
}

struct FakePeer {
  std::vector<roomcast::v1::Envelope> sent;
  std::vector<std::string> closed;

  roomcast::editor::PeerLink link() {
    roomcast::editor::PeerLink l;
    l.send = [this](const roomcast::v1::Envelope& e, bool) {
      sent.push_back(e);
      return true;
    };
    l.close = [this](const std::string& r) { closed.push_back(r); };
    return l;
  }

  // Every sent envelope for which pred is true, in order.
  template <typename Pred>
  std::vector<roomcast::v1::Envelope> all(Pred pred) const {
    std::vector<roomcast::v1::Envelope> out;
    for (const auto& e : sent)
      if (pred(e)) out.push_back(e);
    return out;
  }

  // The last StreamControl sent, if any.
  std::optional<roomcast::v1::StreamControl> lastStreamControl() const {
    std::optional<roomcast::v1::StreamControl> sc;
    for (const auto& e : sent)
      if (e.has_stream_control()) sc = e.stream_control();
    return sc;
  }

  // The code of the last Error sent, if any.
  std::optional<roomcast::v1::Error::Code> lastError() const {
    for (auto it = sent.rbegin(); it != sent.rend(); ++it)
      if (it->has_error()) return it->error().code();
    return std::nullopt;
  }
};

}  // namespace fake

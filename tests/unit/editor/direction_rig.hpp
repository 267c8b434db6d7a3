#pragma once
// A Direction over the example classroom for the unit tests of the on-air choice and the
// operator: the cameras' workers connected (FakePeers), the programme frames and cuts it
// hands to EditorOutputs recorded; the sink says each frame left 3 ms after its capture.
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fake_jpeg.hpp"
#include "fake_peer.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/direction.hpp"
#include "roomcast/editor/peer_table.hpp"

namespace fake {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
constexpr std::int64_t kFrame = 33'333;

// A full 640x480 frame of `cam` (a fake JPEG whose bytes name the camera and the frame).
inline roomcast::v1::Frame fullFrame(const std::string& cam, std::uint64_t seq, std::int64_t t) {
  roomcast::v1::Frame f;
  f.set_camera_id(cam);
  f.set_seq(seq);
  f.set_capture_time_us(t);
  f.set_kind(roomcast::v1::FRAME_KIND_FULL);
  f.set_width_px(640);
  f.set_height_px(480);
  f.set_jpeg(jpeg(640, 480, cam + std::to_string(seq)));
  return f;
}

// The classroom at 30 programme frames per second with a 0.5 s shortest shot and a 0.1 s hold.
inline roomcast::RoomConfig directionRoom() {
  auto r = classroom();
  r.output.programme_fps = 30;
  r.director.min_shot_s = 0.5;
  r.director.switch_hold_s = 0.1;
  return r;
}

struct DirectionRig {
  roomcast::RoomConfig room;
  roomcast::editor::EditorCounters counters;
  roomcast::editor::PeerTable peers{counters};
  roomcast::editor::CameraRegistry registry;
  roomcast::editor::EditorOutputs outputs;
  std::vector<roomcast::editor::ProgrammeFrame> programme;
  std::vector<roomcast::editor::Cut> cuts;
  roomcast::editor::Direction direction;
  std::deque<FakePeer> workers;  // one per joined camera, never moved

  explicit DirectionRig(roomcast::RoomConfig r)
      : room(std::move(r)),
        registry(roomcast::editor::CameraRegistry::Params{}, ids(room)),
        outputs(makeOutputs()),
        direction(room, registry, peers, outputs, counters) {}

  // Camera `cam`'s worker connects as peer `id`; its FakePeer is returned.
  FakePeer& join(roomcast::editor::PeerId id, const std::string& cam) {
    FakePeer& fp = workers.emplace_back();
    roomcast::editor::Peer& p = peers.add(id);
    p.link = fp.link();
    p.role = roomcast::editor::PeerRole::Worker;
    p.camera_id = cam;
    peers.bindWorker(cam, id);
    EXPECT_EQ(registry.connect(workerHello(cam).worker_hello(), kT0), "");
    direction.onWorkerJoined(at(kT0));
    return fp;
  }
  void report(const std::string& cam, std::uint64_t seq, std::int64_t t, double rho) {
    const auto r =
        trackReport(cam, seq, t, roomcast::v1::TRACK_STATUS_TRACKING, rho).track_report();
    ASSERT_EQ(registry.addReport(cam, r, t + 1000), "");
    direction.onReport(r, at(t + 1000));
  }
  void frame(const std::string& cam, std::uint64_t seq, std::int64_t t) {
    ASSERT_EQ(registry.addFrame(cam, fullFrame(cam, seq, t), t + 3000), "");
    direction.onFullFrame(cam, seq, at(t + 3000));
  }

 private:
  static std::vector<std::string> ids(const roomcast::RoomConfig& r) {
    std::vector<std::string> out;
    for (const auto& c : r.cameras) out.push_back(c.id);
    return out;
  }
  roomcast::editor::EditorOutputs makeOutputs() {
    roomcast::editor::EditorOutputs o;
    o.programme = [this](const roomcast::editor::ProgrammeFrame& f) {
      programme.push_back(f);
      return f.capture_time_us + 3000;
    };
    o.cut = [this](const roomcast::editor::Cut& c) { cuts.push_back(c); };
    return o;
  }
};

}  // namespace fake

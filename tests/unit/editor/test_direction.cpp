// Direction on its own: the one owner of the on-air and the programme camera. A cut moves
// the programme only when the new camera's first full frame is here (make before break),
// unless the old camera is not feeding it; a departing programme camera hands over at once;
// only the programme camera's frames reach the programme, and its latency is the sink's.
#include <gtest/gtest.h>

#include "fake_jpeg.hpp"
#include "fake_peer.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/direction.hpp"
#include "roomcast/editor/peer_table.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
constexpr std::int64_t kFrame = 33'333;

v1::Frame fullFrame(const std::string& cam, std::uint64_t seq, std::int64_t t) {
  v1::Frame f;
  f.set_camera_id(cam);
  f.set_seq(seq);
  f.set_capture_time_us(t);
  f.set_kind(v1::FRAME_KIND_FULL);
  f.set_width_px(640);
  f.set_height_px(480);
  f.set_jpeg(fake::jpeg(640, 480, cam + std::to_string(seq)));
  return f;
}

// A Direction over cam2 and cam3 of the classroom, their workers connected (FakePeers), the
// programme frames it sends recorded; the sink says each left 3 ms after its capture.
struct Rig {
  roomcast::RoomConfig room;
  EditorCounters counters;
  PeerTable peers{counters};
  CameraRegistry registry;
  EditorOutputs outputs;
  std::vector<ProgrammeFrame> programme;
  std::vector<Cut> cuts;
  Direction direction;
  fake::FakePeer cam2, cam3;

  static roomcast::RoomConfig makeRoom() {
    auto r = fake::classroom();
    r.output.programme_fps = 30;
    r.director.min_shot_s = 0.5;
    r.director.switch_hold_s = 0.1;
    return r;
  }
  static std::vector<std::string> ids(const roomcast::RoomConfig& r) {
    std::vector<std::string> out;
    for (const auto& c : r.cameras) out.push_back(c.id);
    return out;
  }
  EditorOutputs makeOutputs() {
    EditorOutputs o;
    o.programme = [this](const ProgrammeFrame& f) {
      programme.push_back(f);
      return f.capture_time_us + 3000;
    };
    o.cut = [this](const Cut& c) { cuts.push_back(c); };
    return o;
  }

  Rig()
      : room(makeRoom()),
        registry(CameraRegistry::Params{}, ids(room)),
        outputs(makeOutputs()),
        direction(room, registry, peers, outputs, counters) {
    join(2, "cam2", cam2);
    join(3, "cam3", cam3);
  }

  void join(PeerId id, const std::string& cam, fake::FakePeer& fp) {
    Peer& p = peers.add(id);
    p.link = fp.link();
    p.role = PeerRole::Worker;
    p.camera_id = cam;
    peers.bindWorker(cam, id);
    ASSERT_EQ(registry.connect(fake::workerHello(cam).worker_hello(), kT0), "");
    direction.onWorkerJoined(fake::at(kT0));
  }
  void report(const std::string& cam, std::uint64_t seq, std::int64_t t, double rho) {
    const auto r = fake::trackReport(cam, seq, t, v1::TRACK_STATUS_TRACKING, rho).track_report();
    ASSERT_EQ(registry.addReport(cam, r, t + 1000), "");
    direction.onReport(r, fake::at(t + 1000));
  }
  void frame(const std::string& cam, std::uint64_t seq, std::int64_t t) {
    ASSERT_EQ(registry.addFrame(cam, fullFrame(cam, seq, t), t + 3000), "");
    direction.onFullFrame(cam, seq, fake::at(t + 3000));
  }
};

}  // namespace

TEST(Direction, ACutMovesTheProgrammeOnlyWithTheNewCamerasFirstFrame) {
  Rig rig;
  std::int64_t t = kT0;
  std::uint64_t k = 0;
  for (; k < 30; ++k, t += kFrame) {
    rig.report("cam2", k, t, 0.9);
    rig.report("cam3", k, t, 0.6);
    rig.frame("cam2", k, t);
  }
  ASSERT_EQ(rig.direction.onAir(), "cam2");
  EXPECT_EQ(rig.direction.programmeCamera(), "cam2");
  ASSERT_FALSE(rig.programme.empty());
  EXPECT_NEAR(rig.direction.programme().latencyMsPercentile(50), 3.0, 1e-9);  // the sink's
  for (int j = 0; j < 10; ++j, ++k, t += kFrame) {
    rig.report("cam2", k, t, 0.6);
    rig.report("cam3", k, t, 0.95);
    rig.frame("cam2", k, t);  // cam2 still feeds the programme
  }
  ASSERT_EQ(rig.direction.onAir(), "cam3");
  ASSERT_FALSE(rig.cuts.empty());
  EXPECT_EQ(rig.cuts.back().from, "cam2");
  EXPECT_EQ(rig.cuts.back().to, "cam3");
  EXPECT_EQ(rig.direction.programmeCamera(), "cam2");
  EXPECT_EQ(rig.programme.back().camera_id, "cam2");
  EXPECT_TRUE(rig.cam2.lastStreamControl()->full_frames());
  EXPECT_TRUE(rig.cam3.lastStreamControl()->full_frames());
  rig.frame("cam3", k, t);
  EXPECT_EQ(rig.direction.programmeCamera(), "cam3");
  EXPECT_EQ(rig.programme.back().camera_id, "cam3");
  EXPECT_FALSE(rig.cam2.lastStreamControl()->full_frames());
  // Frames of a camera that is neither on air nor the programme's never reach it.
  const auto sent = rig.programme.size();
  rig.frame("cam2", k + 1, t + kFrame);
  EXPECT_EQ(rig.programme.size(), sent);
}

TEST(Direction, ACameraThatIsNotFeedingTheProgrammeHandsOverAtTheCut) {
  Rig rig;
  std::int64_t t = kT0;
  std::uint64_t k = 0;
  for (; k < 30; ++k, t += kFrame) {  // no full frames at all
    rig.report("cam2", k, t, 0.9);
    rig.report("cam3", k, t, 0.6);
  }
  ASSERT_EQ(rig.direction.onAir(), "cam2");
  EXPECT_EQ(rig.direction.programmeCamera(), "cam2");
  for (int j = 0; j < 10; ++j, ++k, t += kFrame) {
    rig.report("cam2", k, t, 0.6);
    rig.report("cam3", k, t, 0.95);
  }
  ASSERT_EQ(rig.direction.onAir(), "cam3");
  EXPECT_EQ(rig.direction.programmeCamera(), "cam3");
  EXPECT_FALSE(rig.cam2.lastStreamControl()->full_frames());
}

TEST(Direction, TheProgrammeCameraLeavingDuringAHandoverGivesItToTheOnAirCamera) {
  Rig rig;
  std::int64_t t = kT0;
  std::uint64_t k = 0;
  for (; k < 30; ++k, t += kFrame) {
    rig.report("cam2", k, t, 0.9);
    rig.report("cam3", k, t, 0.6);
    rig.frame("cam2", k, t);
  }
  for (int j = 0; j < 10; ++j, ++k, t += kFrame) {
    rig.report("cam2", k, t, 0.6);
    rig.report("cam3", k, t, 0.95);
    rig.frame("cam2", k, t);
  }
  ASSERT_EQ(rig.direction.onAir(), "cam3");
  ASSERT_EQ(rig.direction.programmeCamera(), "cam2");
  // cam2's worker goes: the programme waits for cam3 only.
  rig.peers.remove(2);
  rig.registry.disconnect("cam2", "gone");
  rig.direction.onWorkerLeft("cam2", fake::at(t));
  EXPECT_EQ(rig.direction.programmeCamera(), "cam3");
  EXPECT_EQ(rig.direction.onAir(), "cam3");
}

// The editor's protocol logic without sockets: session order, config hand-out, clock,
// direction of messages, bad values, the director's StreamControl, hints, the programme and
// handhelds.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <filesystem>

#include "fake_jpeg.hpp"
#include "fake_peer.hpp"
#include "roomcast/common/auth.hpp"
#include "roomcast/common/camera.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/input/pointer_injector.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
constexpr std::int64_t kFrame = 33'333;

using fake::FakePeer;
using fake::trackReport;
using fake::workerHello;

roomcast::RoomConfig room() {
  auto r = fake::classroom();
  r.output.programme_fps = 30;
  return r;
}

v1::Envelope fullFrame(const std::string& cam, std::uint64_t seq, std::int64_t t) {
  v1::Envelope e;
  auto* f = e.mutable_frame();
  f->set_camera_id(cam);
  f->set_seq(seq);
  f->set_capture_time_us(t);
  f->set_kind(v1::FRAME_KIND_FULL);
  f->set_width_px(640);
  f->set_height_px(480);
  f->set_jpeg(fake::jpeg(640, 480, cam + std::to_string(seq)));
  return e;
}

v1::TargetModel frontModel() {
  v1::TargetModel m;
  m.set_view("front");
  m.set_bins_c0(8);
  m.set_bins_c1(8);
  m.set_bins_c2(8);
  m.set_color_space("bgr");
  for (int i = 0; i < 512; ++i) m.add_histogram(1.0f / 512);
  return m;
}

// A paired handheld's challenge-response (proto/roomcast.proto, "Authentication").
void authenticateHandheld(EditorCore& core, PeerId id, FakePeer& p, const std::string& device,
                          const std::string& token) {
  const std::string counter(32, 'c');
  v1::Envelope e;
  e.mutable_auth_response()->set_role("handheld");
  e.mutable_auth_response()->set_identity(device);
  e.mutable_auth_response()->set_counter_nonce(counter);
  e.mutable_auth_response()->set_protocol_version(roomcast::kProtocolVersion);
  core.onMessage(id, e, fake::at(kT0));
  ASSERT_TRUE(p.sent.back().has_auth_challenge());
  e.mutable_auth_response()->set_mac(roomcast::clientAuthMac(
      token, "handheld", device, p.sent.back().auth_challenge().nonce(), counter));
  core.onMessage(id, e, fake::at(kT0));
}

}  // namespace

TEST(EditorCore, WorkerHelloGetsItsConfigAndStreamControl) {
  EditorCore core(room(), {frontModel()}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "127.0.0.1:5000", fake::at(kT0));
  core.onMessage(1, workerHello("cam2"), fake::at(kT0));
  ASSERT_GE(p.sent.size(), 2u);
  ASSERT_TRUE(p.sent[0].has_worker_config());
  const auto& cfg = p.sent[0].worker_config();
  EXPECT_EQ(cfg.camera_id(), "cam2");
  const auto cam = roomcast::parseCamera(cfg.calibration_yaml(), "cam2");
  const auto r = room();
  const auto want = roomcast::cameraModel(r, *r.camera("cam2"));
  EXPECT_NEAR(cam.K(0, 0), want.K(0, 0), 1e-6);
  EXPECT_NEAR(cam.t[1], want.t[1], 1e-9);
  EXPECT_EQ(cfg.tracker().num_particles(), 200u);
  EXPECT_FLOAT_EQ(cfg.tracker().kickoff_fraction(), 0.1f);
  ASSERT_EQ(cfg.models_size(), 1);
  EXPECT_EQ(cfg.models(0).view(), "front");
  EXPECT_EQ(cfg.thumbnail_width_px(), 320u);
  ASSERT_TRUE(p.lastStreamControl());
  EXPECT_TRUE(p.closed.empty());
}

// A worker whose frames differ a little from the calibration (a video cropped by the encoder)
// gets the calibration fitted by common's rule (a centred crop: the principal point moves by
// half the difference); one that differs grossly gets none, is counted and still serves its
// camera (it tracks, without epipolar geometry).
TEST(EditorCore, WorkerHelloSizeIsFittedToTheCalibration) {
  const auto r = room();
  const auto want = roomcast::cameraModel(r, *r.camera("cam2"));
  ASSERT_EQ(want.image_size, cv::Size(640, 480));
  EditorCore core(r, {frontModel()}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "127.0.0.1:5000", fake::at(kT0));
  auto hello = workerHello("cam2");
  hello.mutable_worker_hello()->set_width_px(636);
  core.onMessage(1, hello, fake::at(kT0));
  ASSERT_FALSE(p.sent.empty());
  ASSERT_TRUE(p.sent[0].has_worker_config());
  const auto cam = roomcast::parseCamera(p.sent[0].worker_config().calibration_yaml(), "cam2");
  EXPECT_EQ(cam.image_size, cv::Size(636, 480));
  EXPECT_NEAR(cam.K(0, 2), want.K(0, 2) - 2.0, 1e-9);
  EXPECT_NEAR(cam.K(1, 2), want.K(1, 2), 1e-9);
  EXPECT_EQ(core.counters().rejected_values, 0u);

  FakePeer q;
  core.onConnect(2, q.link(), "127.0.0.1:5001", fake::at(kT0));
  auto half = workerHello("cam3");
  half.mutable_worker_hello()->set_width_px(320);
  half.mutable_worker_hello()->set_height_px(240);
  core.onMessage(2, half, fake::at(kT0));
  ASSERT_FALSE(q.sent.empty());
  ASSERT_TRUE(q.sent[0].has_worker_config());
  EXPECT_TRUE(q.sent[0].worker_config().calibration_yaml().empty());
  EXPECT_EQ(core.counters().rejected_values, 1u);
  EXPECT_TRUE(q.closed.empty());
}

// A calibration whose extrinsics no camera of the room can have (its centre kilometres away:
// a translation in mm read as m; or looking away from the room) is refused for its camera
// alone: its worker gets no calibration, the refusal is counted, the session is kept, and the
// other cameras get theirs.
TEST(EditorCore, AbsurdExtrinsicsAreRefusedForThatCameraAlone) {
  auto r = room();
  for (auto& c : r.cameras) {
    if (c.id == "cam3") c.pose->position_m = {7600, 3600, 2000};  // mm, read as m
    if (c.id == "cam2")
      c.pose->look_at_m = c.pose->position_m - (c.pose->look_at_m - c.pose->position_m);
  }
  EditorCore core(r, {frontModel()}, {});
  FakePeer p2, p3, p1;
  core.onConnect(1, p3.link(), "127.0.0.1:5000", fake::at(kT0));
  core.onMessage(1, workerHello("cam3"), fake::at(kT0));
  ASSERT_FALSE(p3.sent.empty());
  ASSERT_TRUE(p3.sent[0].has_worker_config());
  EXPECT_TRUE(p3.sent[0].worker_config().calibration_yaml().empty());
  EXPECT_EQ(core.counters().rejected_values, 1u);
  EXPECT_TRUE(p3.closed.empty());
  core.onConnect(2, p2.link(), "127.0.0.1:5001", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  ASSERT_FALSE(p2.sent.empty());
  EXPECT_TRUE(p2.sent[0].worker_config().calibration_yaml().empty());
  EXPECT_EQ(core.counters().rejected_values, 2u);
  core.onConnect(3, p1.link(), "127.0.0.1:5002", fake::at(kT0));
  core.onMessage(3, workerHello("cam1"), fake::at(kT0));
  ASSERT_FALSE(p1.sent.empty());
  EXPECT_FALSE(p1.sent[0].worker_config().calibration_yaml().empty());
  EXPECT_EQ(core.counters().rejected_values, 2u);
}

// Every tracker key of the room file reaches the worker: a field missing from the
// WorkerConfig arrives as 0, and the worker would track without an appearance floor, search
// samples, surround weighting or size range.
TEST(EditorCore, WorkerConfigCarriesEveryTrackerKey) {
  auto r = room();
  r.tracker.appearance_min_rho = 0.55;
  r.tracker.search_fraction = 0.12;
  r.tracker.surround_weight = 0.4;
  r.tracker.tracking_search_fraction = 0.07;
  r.tracker.scale_range = 1.8;
  EditorCore core(r, {frontModel()}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "127.0.0.1:5000", fake::at(kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  ASSERT_FALSE(p.sent.empty());
  ASSERT_TRUE(p.sent[0].has_worker_config());
  const auto& t = p.sent[0].worker_config().tracker();
  EXPECT_FLOAT_EQ(t.appearance_min_rho(), 0.55f);
  EXPECT_FLOAT_EQ(t.search_fraction(), 0.12f);
  EXPECT_FLOAT_EQ(t.surround_weight(), 0.4f);
  EXPECT_FLOAT_EQ(t.tracking_search_fraction(), 0.07f);
  EXPECT_FLOAT_EQ(t.scale_range(), 1.8f);
}

// A camera with its own models gets those; the others get the shared ones.
TEST(EditorCore, PerCameraModelsReplaceTheSharedOnes) {
  EditorCore core(room(), {frontModel()}, {});
  v1::TargetModel own = frontModel();
  own.set_view("front");
  own.set_histogram(0, 0.5f);
  v1::TargetModel back = frontModel();
  back.set_view("back");
  core.setCameraTargetModels({{"cam2", {own, back}}});
  FakePeer a, b;
  core.onConnect(1, a.link(), "127.0.0.1:5000", fake::at(kT0));
  core.onMessage(1, workerHello("cam2"), fake::at(kT0));
  core.onConnect(2, b.link(), "127.0.0.1:5001", fake::at(kT0));
  core.onMessage(2, workerHello("cam3"), fake::at(kT0));
  ASSERT_TRUE(a.sent.at(0).has_worker_config());
  ASSERT_TRUE(b.sent.at(0).has_worker_config());
  const auto& ca = a.sent[0].worker_config();
  ASSERT_EQ(ca.models_size(), 2);
  EXPECT_EQ(ca.models(0).view(), "front");
  EXPECT_FLOAT_EQ(ca.models(0).histogram(0), 0.5f);
  EXPECT_EQ(ca.models(1).view(), "back");
  const auto& cb = b.sent[0].worker_config();
  ASSERT_EQ(cb.models_size(), 1);
  EXPECT_FLOAT_EQ(cb.models(0).histogram(0), 1.0f / 512);
}

TEST(EditorCore, UnknownCameraAndSecondWorkerAreRefused) {
  EditorCore core(room(), {}, {});
  FakePeer a, b, c;
  core.onConnect(1, a.link(), "a", fake::at(kT0));
  core.onMessage(1, workerHello("cam9"), fake::at(kT0));
  ASSERT_FALSE(a.sent.empty());
  EXPECT_EQ(a.sent.back().error().code(), v1::Error::ERROR_UNKNOWN_CAMERA);
  EXPECT_EQ(a.closed.size(), 1u);
  core.onConnect(2, b.link(), "b", fake::at(kT0));
  core.onMessage(2, workerHello("cam1"), fake::at(kT0));
  core.onConnect(3, c.link(), "c", fake::at(kT0));
  core.onMessage(3, workerHello("cam1"), fake::at(kT0));
  EXPECT_TRUE(b.closed.empty());
  ASSERT_EQ(c.closed.size(), 1u);
  EXPECT_NE(c.closed[0].find("already"), std::string::npos);
}

TEST(EditorCore, ClockPingIsAnsweredAtOnce) {
  EditorCore core(room(), {}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  v1::Envelope ping;
  ping.mutable_clock_ping()->set_id(42);
  ping.mutable_clock_ping()->set_t0_us(123);
  core.onMessage(1, ping, fake::at(kT0 + 7));  // allowed before the hello
  ASSERT_EQ(p.sent.size(), 1u);
  ASSERT_TRUE(p.sent[0].has_clock_pong());
  EXPECT_EQ(p.sent[0].clock_pong().id(), 42u);
  EXPECT_EQ(p.sent[0].clock_pong().t0_us(), 123);
  EXPECT_EQ(p.sent[0].clock_pong().t1_us(), kT0 + 7);
  EXPECT_EQ(p.sent[0].clock_pong().t2_us(), kT0 + 7);
}

TEST(EditorCore, MessagesOutOfPlaceCloseThatPeerOnly) {
  EditorCore core(room(), {}, {});
  FakePeer early, backwards, good;
  core.onConnect(1, early.link(), "a", fake::at(kT0));
  core.onMessage(1, trackReport("cam1", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9), fake::at(kT0));
  ASSERT_EQ(early.closed.size(), 1u);
  EXPECT_EQ(early.sent.back().error().code(), v1::Error::ERROR_UNEXPECTED);

  core.onConnect(2, good.link(), "b", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  core.onConnect(3, backwards.link(), "c", fake::at(kT0));
  core.onMessage(3, workerHello("cam3"), fake::at(kT0));
  v1::Envelope hint;
  hint.mutable_reinit_hint()->set_camera_id("cam3");
  core.onMessage(3, hint, fake::at(kT0));
  ASSERT_EQ(backwards.closed.size(), 1u);
  EXPECT_NE(backwards.closed[0].find("from the editor"), std::string::npos);
  EXPECT_TRUE(good.closed.empty());
  EXPECT_EQ(core.counters().protocol_errors, 2u);
}

TEST(EditorCore, BadValuesAreRejectedNotFatal) {
  EditorCore core(room(), {}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  auto bad = trackReport("cam1", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9);
  bad.mutable_track_report()->mutable_estimate()->set_x_px(std::numeric_limits<float>::quiet_NaN());
  core.onMessage(1, bad, fake::at(kT0));
  auto other =
      trackReport("cam2", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9);  // not this worker's camera
  core.onMessage(1, other, fake::at(kT0));
  EXPECT_TRUE(p.closed.empty());
  EXPECT_EQ(core.counters().rejected_values, 2u);
  const auto state = core.stateJson(fake::at(kT0));
  EXPECT_EQ(state["cameras"][0]["counters"]["rejected"], 1);
}

TEST(EditorCore, HandshakeTimeoutClosesSilentPeers) {
  EditorCore core(room(), {}, {});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  core.tick(fake::at(kT0 + 1'000'000));
  EXPECT_TRUE(p.closed.empty());
  core.tick(fake::at(kT0 + 6'000'000));
  ASSERT_EQ(p.closed.size(), 1u);
  EXPECT_NE(p.closed[0].find("no hello"), std::string::npos);
}

TEST(EditorCore, OnAirCameraAndViewersGetFullFramesOthersDoNot) {
  int cam3_viewers = 0;
  EditorOutputs out;
  out.viewers = [&](const std::string& cam) { return cam == "cam3" ? cam3_viewers : 0; };
  EditorCore core(room(), {frontModel()}, out);
  FakePeer p[3];
  const char* ids[3] = {"cam1", "cam2", "cam3"};
  for (int i = 0; i < 3; ++i) {
    core.onConnect(i + 1, p[i].link(), "a", fake::at(kT0));
    core.onMessage(i + 1, workerHello(ids[i]), fake::at(kT0));
  }
  std::int64_t t = kT0;
  // The wide camera is on air from the first hello (nobody tracks yet), for the minimum
  // shot length; then the best tracking camera.
  EXPECT_EQ(core.onAir(), "cam1");
  for (int k = 0; k < 90; ++k, t += kFrame) {
    core.onMessage(1, trackReport("cam1", k, t, v1::TRACK_STATUS_TRACKING, 0.6),
                   fake::at(t + 2000));
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.9),
                   fake::at(t + 2000));
    core.onMessage(3, trackReport("cam3", k, t, v1::TRACK_STATUS_TRACKING, 0.7),
                   fake::at(t + 2000));
  }
  EXPECT_EQ(core.onAir(), "cam2");
  ASSERT_TRUE(p[1].lastStreamControl());
  EXPECT_TRUE(p[1].lastStreamControl()->full_frames());
  EXPECT_EQ(p[1].lastStreamControl()->reason(), "on air");
  EXPECT_FALSE(p[0].lastStreamControl()->full_frames());
  EXPECT_FALSE(p[2].lastStreamControl()->full_frames());
  cam3_viewers = 1;
  core.viewersChanged(fake::at(t));
  EXPECT_TRUE(p[2].lastStreamControl()->full_frames());
  EXPECT_EQ(p[2].lastStreamControl()->reason(), "viewer");
  cam3_viewers = 0;
  core.viewersChanged(fake::at(t));
  EXPECT_FALSE(p[2].lastStreamControl()->full_frames());
}

TEST(EditorCore, ProgrammePassesTheOnAirJpegThroughAndMakesBeforeBreak) {
  std::vector<ProgrammeFrame> programme;
  EditorOutputs out;
  out.programme = [&](const ProgrammeFrame& f) {
    programme.push_back(f);
    return f.capture_time_us + 3000;  // it left 3 ms after its capture
  };
  auto r = room();
  r.director.min_shot_s = 0.5;
  r.director.switch_hold_s = 0.1;
  EditorCore core(r, {frontModel()}, out);
  FakePeer p2, p3;
  core.onConnect(2, p2.link(), "a", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  core.onConnect(3, p3.link(), "b", fake::at(kT0));
  core.onMessage(3, workerHello("cam3"), fake::at(kT0));
  std::int64_t t = kT0;
  int k = 0;
  for (; k < 30; ++k, t += kFrame) {
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.9),
                   fake::at(t + 1000));
    core.onMessage(3, trackReport("cam3", k, t, v1::TRACK_STATUS_TRACKING, 0.6),
                   fake::at(t + 1000));
    core.onMessage(2, fullFrame("cam2", k, t), fake::at(t + 3000));
  }
  ASSERT_EQ(core.onAir(), "cam2");
  ASSERT_GE(programme.size(), 25u);
  EXPECT_EQ(programme.back().camera_id, "cam2");
  EXPECT_EQ(*programme.back().jpeg, fullFrame("cam2", k - 1, 0).frame().jpeg());  // passthrough
  EXPECT_NEAR(core.latencyMsPercentile(50), 3.0, 0.5);
  // cam3 becomes much better: cut. cam2 keeps sending full frames until cam3's first one.
  for (int j = 0; j < 10; ++j, ++k, t += kFrame) {
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.6),
                   fake::at(t + 1000));
    core.onMessage(3, trackReport("cam3", k, t, v1::TRACK_STATUS_TRACKING, 0.95),
                   fake::at(t + 1000));
  }
  ASSERT_EQ(core.onAir(), "cam3");
  EXPECT_TRUE(p3.lastStreamControl()->full_frames());
  EXPECT_TRUE(p2.lastStreamControl()->full_frames());  // still feeding the programme
  EXPECT_EQ(p2.lastStreamControl()->reason(), "on air");
  core.onMessage(2, fullFrame("cam2", k, t), fake::at(t + 3000));
  EXPECT_EQ(programme.back().camera_id, "cam2");
  core.onMessage(3, fullFrame("cam3", k, t), fake::at(t + 3000));
  EXPECT_EQ(programme.back().camera_id, "cam3");
  EXPECT_FALSE(p2.lastStreamControl()->full_frames());
  const auto cuts = core.cuts();
  ASSERT_GE(cuts.size(), 2u);
  EXPECT_EQ(cuts.back().to, "cam3");
}

// A worker's full frame whose JPEG header declares 60000x60000 is refused by its header: not
// relayed to viewers, not decoded for reframing, counted per camera in /api/state; the worker
// stays, and its next good frame goes out.
TEST(EditorCore, AFrameDeclaringAHugeSizeIsRefusedByItsHeaderNotRelayed) {
  std::vector<ProgrammeFrame> programme;
  std::vector<std::string> relayed;
  EditorOutputs out;
  out.programme = [&](const ProgrammeFrame& f) {
    programme.push_back(f);
    return f.capture_time_us + 3000;
  };
  out.camera_full = [&](const std::string&, const JpegFrame& f) { relayed.push_back(*f.jpeg); };
  auto r = room();
  r.output.reframe = true;
  EditorCore core(r, {frontModel()}, out);
  FakePeer p;
  core.onConnect(2, p.link(), "a", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  std::int64_t t = kT0;
  for (int k = 0; k < 5; ++k, t += kFrame)
    core.onMessage(2, trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, 0.9),
                   fake::at(t + 1000));
  ASSERT_EQ(core.onAir(), "cam2");
  auto huge = fullFrame("cam2", 5, t);
  huge.mutable_frame()->set_jpeg(fake::jpeg(60000, 60000));
  core.onMessage(2, huge, fake::at(t + 3000));
  EXPECT_TRUE(p.closed.empty());
  EXPECT_TRUE(relayed.empty());
  EXPECT_TRUE(programme.empty());
  const auto state = core.stateJson(fake::at(t + 3000));
  EXPECT_EQ(state["cameras"][1]["id"], "cam2");
  EXPECT_EQ(state["cameras"][1]["counters"]["images_rejected"], 1);
  EXPECT_EQ(state["cameras"][1]["counters"]["full_frames"], 0);
  core.onMessage(2, fullFrame("cam2", 6, t + kFrame), fake::at(t + kFrame + 3000));
  EXPECT_EQ(relayed.size(), 1u);
}

TEST(EditorCore, LostCameraGetsAPointHintFromTwoTrackingCameras) {
  const auto r = room();
  EditorCore core(r, {frontModel()}, {});
  FakePeer p[3];
  const char* ids[3] = {"cam1", "cam2", "cam3"};
  for (int i = 0; i < 3; ++i) {
    core.onConnect(i + 1, p[i].link(), "a", fake::at(kT0));
    core.onMessage(i + 1, workerHello(ids[i]), fake::at(kT0));
  }
  const cv::Vec3d head{3.8, 1.9, 1.6};
  std::vector<roomcast::CameraModel> cams;
  for (const auto& c : r.cameras) cams.push_back(roomcast::cameraModel(r, c));
  std::int64_t t = kT0;
  for (int k = 0; k < 5; ++k, t += kFrame) {
    for (int i = 0; i < 2; ++i) {
      const auto px = cams[i].project(head);
      core.onMessage(
          i + 1, trackReport(ids[i], k, t + 1000 * i, v1::TRACK_STATUS_TRACKING, 0.8, px->x, px->y),
          fake::at(t + 2000));
    }
    core.onMessage(3, trackReport("cam3", k, t + 5000, v1::TRACK_STATUS_LOST, 0.2),
                   fake::at(t + 6000));
  }
  const auto hints = p[2].all([](const v1::Envelope& e) { return e.has_reinit_hint(); });
  ASSERT_GE(hints.size(), 1u);
  const auto& h = hints.back().reinit_hint();
  EXPECT_EQ(h.kind(), v1::ReinitHint::KIND_POINT);
  const auto want = cams[2].project(head);
  EXPECT_NEAR(h.x_px(), want->x, 2.0);
  EXPECT_NEAR(h.y_px(), want->y, 2.0);
  EXPECT_GT(h.ref_capture_time_us(), 0);
  EXPECT_TRUE(p[0].all([](const v1::Envelope& e) { return e.has_reinit_hint(); }).empty());
  EXPECT_GE(core.counters().hints_sent, 1u);
}

// Enrol once, the room learns: cam1 and cam2 agree on the head, cam3 (its colours do not
// match the enrolled model) is lost; its worker is asked for samples at the head's projection,
// its answers make a model of its own, which it gets in a new WorkerConfig and which
// /api/state and EditorOutputs::learnt_models show. A result for another camera is refused.
// (Before the model learner, cam3 got no ModelSample and no second WorkerConfig.)
TEST(EditorCore, ALostCameraLearnsItsOwnModelFromTheConsensus) {
  auto r = room();
  r.learning.min_frames = 3;
  r.learning.min_span_s = 0.2;
  r.learning.sample_hz = 10;
  std::vector<std::pair<std::string, std::size_t>> saved;
  roomcast::editor::EditorOutputs out;
  out.learnt_models = [&](const std::string& cam, const std::vector<v1::TargetModel>& m) {
    saved.emplace_back(cam, m.size());
  };
  EditorCore core(r, {frontModel()}, out);
  FakePeer p[3];
  const char* ids[3] = {"cam1", "cam2", "cam3"};
  for (int i = 0; i < 3; ++i) {
    core.onConnect(i + 1, p[i].link(), "a", fake::at(kT0));
    core.onMessage(i + 1, workerHello(ids[i]), fake::at(kT0));
  }
  std::vector<roomcast::CameraModel> cams;
  for (const auto& c : r.cameras) cams.push_back(roomcast::cameraModel(r, c));
  std::int64_t t = kT0;
  int answered = 0;
  for (int k = 0; k < 40; ++k, t += kFrame) {
    const cv::Vec3d head{3.0 + 0.02 * k, 1.9, 1.6};  // walking along x at 0.6 m/s
    for (int i = 0; i < 2; ++i) {
      const auto px = cams[i].project(head);
      auto env = trackReport(ids[i], k, t + 1000 * i, v1::TRACK_STATUS_TRACKING, 0.8, px->x, px->y);
      const double z = (cams[i].R * head + cams[i].t)[2];
      env.mutable_track_report()->mutable_estimate()->set_hx_px(0.1 * cams[i].K(0, 0) / z);
      env.mutable_track_report()->mutable_estimate()->set_hy_px(0.12 * cams[i].K(1, 1) / z);
      core.onMessage(i + 1, env, fake::at(t + 2000));
    }
    core.onMessage(3, trackReport("cam3", k, t + 5000, v1::TRACK_STATUS_LOST, 0.2),
                   fake::at(t + 6000));
    // cam3's worker answers every sample it was asked for.
    for (auto& e : p[2].sent) {
      if (!e.has_model_sample()) continue;
      const auto s = e.model_sample();
      e.Clear();
      const auto want = cams[2].project(head);
      EXPECT_NEAR(s.x_px(), want->x, 3.0);
      EXPECT_NEAR(s.y_px(), want->y, 3.0);
      EXPECT_GT(s.vx_px() * s.vx_px() + s.vy_px() * s.vy_px(), 0.01);  // it walks
      v1::Envelope res;
      auto* m = res.mutable_model_sample_result();
      m->set_camera_id("cam3");
      m->set_id(s.id());
      m->set_seq(s.seq());
      *m->mutable_model() = frontModel();
      m->mutable_model()->set_view(s.view());
      m->mutable_model()->set_histogram(0, 0.5f);  // cam3's own colours
      m->set_person_evidence(0.5f);
      ++answered;
      core.onMessage(3, res, fake::at(t + 7000));
    }
  }
  EXPECT_GE(answered, 3);
  // The new WorkerConfig of cam3 carries the learnt model; cam1 never got one.
  const auto configs = p[2].all([](const v1::Envelope& e) { return e.has_worker_config(); });
  ASSERT_EQ(configs.size(), 2u);
  const auto& c = configs.back().worker_config();
  ASSERT_GE(c.models_size(), 1);
  bool own = false;
  for (const auto& m : c.models()) own = own || m.histogram(0) > 0.1f;
  EXPECT_TRUE(own);
  EXPECT_EQ(p[0].all([](const v1::Envelope& e) { return e.has_worker_config(); }).size(), 1u);
  // cam1, confirmed, is asked too, at its own estimate (it never answers here).
  EXPECT_FALSE(p[0].all([](const v1::Envelope& e) { return e.has_model_sample(); }).empty());
  ASSERT_EQ(saved.size(), 1u);
  EXPECT_EQ(saved[0].first, "cam3");
  const auto state = core.stateJson(fake::at(t));
  for (const auto& cam : state["cameras"]) {
    if (cam["id"] != "cam3") continue;
    EXPECT_EQ(cam["learning"]["learnt"].size(), 1u) << cam["learning"].dump();
    EXPECT_EQ(cam["learning"]["samples_answered"], 3) << cam["learning"].dump();
  }
  // A worker answering for another camera is refused and counted.
  v1::Envelope wrong;
  wrong.mutable_model_sample_result()->set_camera_id("cam1");
  const auto before = core.counters().rejected_values;
  core.onMessage(3, wrong, fake::at(t));
  EXPECT_EQ(core.counters().rejected_values, before + 1);
}

// Click-to-enrol (POST /api/enrol): refusals are counted and say why; a click inside cam2's
// image asks its worker for the model there, and its answer becomes the room's front model for
// every worker (today's lecturer), saved through EditorOutputs::enrolled.
TEST(EditorCore, ClickToEnrolAsksTheWorkerAndReplacesTheLecturer) {
  std::vector<std::vector<v1::TargetModel>> saved;
  roomcast::editor::EditorOutputs out;
  out.enrolled = [&](const std::vector<v1::TargetModel>& m) { saved.push_back(m); };
  EditorCore core(room(), {frontModel()}, out);
  FakePeer a, b;
  core.onConnect(1, a.link(), "a", fake::at(kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  core.onConnect(2, b.link(), "b", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  const auto who = std::string("127.0.0.1:40000 (token)");
  // Before any report cam2 has no frame size: 409.
  EXPECT_EQ(core.enrolRequest(R"({"camera":"cam2","x":0.5,"y":0.4})", who, fake::at(kT0)).status,
            409);
  core.onMessage(2, trackReport("cam2", 1, kT0, v1::TRACK_STATUS_SEARCHING, 0.2),
                 fake::at(kT0 + 1000));
  EXPECT_EQ(core.enrolRequest("not json", who, fake::at(kT0)).status, 400);
  EXPECT_EQ(core.enrolRequest(R"({"camera":"cam2","x":0.5})", who, fake::at(kT0)).status, 400);
  EXPECT_EQ(
      core.enrolRequest(R"({"camera":"cam2","x":0.5,"y":0.4,"z":1})", who, fake::at(kT0)).status,
      400);
  const auto unknown =
      core.enrolRequest(R"({"camera":"cam9","x":0.5,"y":0.4})", who, fake::at(kT0));
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(unknown.message.find("cam9"), std::string::npos);
  const auto outside =
      core.enrolRequest(R"({"camera":"cam2","x":1.4,"y":0.4})", who, fake::at(kT0));
  EXPECT_EQ(outside.status, 400);
  EXPECT_NE(outside.message.find("outside the image"), std::string::npos);
  EXPECT_EQ(core.counters().enrol_refused, 6u);
  EXPECT_TRUE(b.all([](const v1::Envelope& e) { return e.has_model_sample(); }).empty());

  const auto ok = core.enrolRequest(R"({"camera":"cam2","x":0.5,"y":0.4})", who, fake::at(kT0));
  ASSERT_EQ(ok.status, 200) << ok.message;
  const auto asked = b.all([](const v1::Envelope& e) { return e.has_model_sample(); });
  ASSERT_EQ(asked.size(), 1u);
  const auto s = asked[0].model_sample();
  EXPECT_NEAR(s.x_px(), 0.5 * 639, 0.5);
  EXPECT_NEAR(s.y_px(), 0.4 * 479, 0.5);
  EXPECT_EQ(s.view(), "front");
  EXPECT_EQ(core.stateJson(fake::at(kT0))["enrolment"]["pending"], true);
  v1::Envelope res;
  auto* m = res.mutable_model_sample_result();
  m->set_camera_id("cam2");
  m->set_id(s.id());
  m->set_seq(2);
  *m->mutable_model() = frontModel();
  m->mutable_model()->set_histogram(7, 0.25f);  // today's lecturer
  m->set_person_evidence(0.4f);
  core.onMessage(2, res, fake::at(kT0 + 2000));
  for (FakePeer* p : {&a, &b}) {
    const auto configs = p->all([](const v1::Envelope& e) { return e.has_worker_config(); });
    ASSERT_EQ(configs.size(), 2u);
    const auto& c = configs.back().worker_config();
    ASSERT_EQ(c.models_size(), 1);
    EXPECT_EQ(c.models(0).view(), "front");
    EXPECT_FLOAT_EQ(c.models(0).histogram(7), 0.25f);
  }
  ASSERT_EQ(saved.size(), 1u);
  EXPECT_FLOAT_EQ(saved[0].at(0).histogram(7), 0.25f);
  const auto state = core.stateJson(fake::at(kT0));
  EXPECT_EQ(state["enrolment"]["ok"], true) << state["enrolment"].dump();
  EXPECT_EQ(state["enrolment"]["requests"], 1);
  EXPECT_EQ(state["enrolment"]["refused"], 6);
}

TEST(EditorCore, DisconnectedOnAirCameraIsReplaced) {
  EditorCore core(room(), {frontModel()}, {});
  FakePeer p2, p3;
  core.onConnect(2, p2.link(), "a", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  core.onConnect(3, p3.link(), "b", fake::at(kT0));
  core.onMessage(3, workerHello("cam3"), fake::at(kT0));
  core.onMessage(2, trackReport("cam2", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9), fake::at(kT0));
  core.onMessage(3, trackReport("cam3", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.5), fake::at(kT0));
  ASSERT_EQ(core.onAir(), "cam2");
  core.onClose(2, "peer closed the connection", fake::at(kT0 + 10'000));
  EXPECT_EQ(core.onAir(), "cam3");
  const auto state = core.stateJson(fake::at(kT0 + 10'000));
  EXPECT_EQ(state["cameras"][1]["status"], "offline");
  EXPECT_NE(state["cameras"][1]["reason"].get<std::string>().find("disconnected"),
            std::string::npos);
  EXPECT_EQ(state["on_air"], "cam3");
}

TEST(EditorCore, HandheldsTakeTurnsWithThePointer) {
  auto injector = roomcast::input::makeInjector("none");
  roomcast::input::MouseService mouse(
      roomcast::input::MouseService::Params::fromConfig(room().mouse), std::move(injector));
  // Both are paired (tokens in a devices file) and authenticate before their hello.
  char dir[] = "/tmp/roomcast-core-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  PairedDevices devices(std::string(dir) + "/paired");
  devices.add({"phone-a", "A", std::string(32, 'a'), 0});
  devices.add({"phone-b", "B", std::string(32, 'b'), 0});
  EditorCore core(room(), {}, {}, &mouse, EditorAuth{"", &devices});
  FakePeer a, b;
  v1::Envelope h;
  h.mutable_handheld_hello()->set_device_id("phone-a");
  h.mutable_handheld_hello()->set_name("A");
  h.mutable_handheld_hello()->set_fps(30);
  core.onConnect(1, a.link(), "a", fake::at(kT0));
  authenticateHandheld(core, 1, a, "phone-a", std::string(32, 'a'));
  core.onMessage(1, h, fake::at(kT0));
  h.mutable_handheld_hello()->set_device_id("phone-b");
  h.mutable_handheld_hello()->set_name("B");
  core.onConnect(2, b.link(), "b", fake::at(kT0));
  authenticateHandheld(core, 2, b, "phone-b", std::string(32, 'b'));
  core.onMessage(2, h, fake::at(kT0));
  ASSERT_TRUE(a.sent.back().has_handheld_status());
  EXPECT_EQ(a.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_CONTROLLING);
  EXPECT_EQ(b.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_WAITING);
  v1::Envelope mv;
  mv.mutable_motion_vector()->set_dx_px(3);
  mv.mutable_motion_vector()->set_confidence(1);
  core.onMessage(1, mv, fake::at(kT0));
  EXPECT_EQ(mouse.counters().vectors, 1u);
  core.onClose(1, "gone", fake::at(kT0));
  EXPECT_EQ(b.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_CONTROLLING);
  // A worker-only message from a handheld is out of place.
  core.onMessage(2, trackReport("cam1", 0, kT0, v1::TRACK_STATUS_TRACKING, 0.9), fake::at(kT0));
  EXPECT_EQ(b.closed.size(), 1u);
  std::filesystem::remove_all(dir);
}

TEST(EditorCore, FaceModeHandheldReportsFacesAndNeverHoldsThePointer) {
  auto injector = roomcast::input::makeInjector("none");
  roomcast::input::MouseService mouse(
      roomcast::input::MouseService::Params::fromConfig(room().mouse), std::move(injector));
  char dir[] = "/tmp/roomcast-core-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  PairedDevices devices(std::string(dir) + "/paired");
  for (const char* id : {"cam-phone", "mouse-phone", "odd-phone"})
    devices.add({id, id, std::string(32, id[0]), 0});
  EditorCore core(room(), {}, {}, &mouse, EditorAuth{"", &devices});
  auto connect = [&core](PeerId id, FakePeer& p, const std::string& device,
                         const std::string& mode) {
    core.onConnect(id, p.link(), device, fake::at(kT0));
    authenticateHandheld(core, id, p, device, std::string(32, device[0]));
    v1::Envelope h;
    h.mutable_handheld_hello()->set_device_id(device);
    h.mutable_handheld_hello()->set_name(device);
    h.mutable_handheld_hello()->set_mode(mode);
    h.mutable_handheld_hello()->set_fps(30);
    core.onMessage(id, h, fake::at(kT0));
  };
  FakePeer face, mousey, odd;
  connect(1, face, "cam-phone", "face");
  ASSERT_TRUE(face.sent.back().has_handheld_status());
  EXPECT_EQ(face.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_WAITING);
  EXPECT_TRUE(mouse.sessions().empty());  // not queued for the pointer
  // A mouse-mode handheld arriving later takes the pointer at once.
  connect(2, mousey, "mouse-phone", "mouse");
  EXPECT_EQ(mousey.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_CONTROLLING);
  // Its faces show in the state; its motion vectors are rejected, not injected.
  v1::Envelope f;
  f.mutable_face_observation()->set_x_px(160);
  f.mutable_face_observation()->set_y_px(120);
  f.mutable_face_observation()->set_width_px(48);
  f.mutable_face_observation()->set_height_px(48);
  f.mutable_face_observation()->set_roll_deg(30);
  core.onMessage(1, f, fake::at(kT0 + kFrame));
  core.onMessage(1, f, fake::at(kT0 + 2 * kFrame));
  v1::Envelope mv;
  mv.mutable_motion_vector()->set_dx_px(3);
  mv.mutable_motion_vector()->set_confidence(1);
  const auto rejected = core.counters().rejected_values;
  core.onMessage(1, mv, fake::at(kT0 + 3 * kFrame));
  EXPECT_EQ(core.counters().rejected_values, rejected + 1);
  EXPECT_EQ(mouse.counters().vectors, 0u);
  EXPECT_TRUE(face.closed.empty());
  const auto state = core.stateJson(fake::at(kT0 + 3 * kFrame));
  ASSERT_EQ(state["face_handhelds"].size(), 1u);
  EXPECT_EQ(state["face_handhelds"][0]["name"], "cam-phone");
  EXPECT_EQ(state["face_handhelds"][0]["faces"], 2);
  EXPECT_NEAR(state["face_handhelds"][0]["last"]["width_px"].get<double>(), 48, 1e-6);
  EXPECT_NEAR(state["face_handhelds"][0]["last"]["age_s"].get<double>(), kFrame * 1e-6, 1e-6);
  ASSERT_EQ(state["handhelds"]["sessions"].size(), 1u);
  EXPECT_EQ(state["handhelds"]["sessions"][0]["name"], "mouse-phone");
  // Leaving does not disturb the pointer's holder.
  core.onClose(1, "gone", fake::at(kT0 + 4 * kFrame));
  EXPECT_EQ(mouse.controller(), std::optional<roomcast::input::SessionId>(2));
  EXPECT_TRUE(core.stateJson(fake::at(kT0 + 4 * kFrame))["face_handhelds"].empty());
  // An unknown mode is a protocol error for that peer.
  connect(3, odd, "odd-phone", "joystick");
  EXPECT_EQ(odd.closed.size(), 1u);
  EXPECT_TRUE(mousey.closed.empty());
  std::filesystem::remove_all(dir);
}

// The operator overrules the director (Direction::applyOperator, EditorCore::operatorRequest,
// POST /api/operator): a pinned camera holds against the director's choice, "wide" shows the
// wide camera, "auto" hands the programme back to the director's current choice by the usual
// make-before-break handover; every operator change is a cut with the reason "operator"; the
// director keeps deciding underneath; a pinned camera that goes offline gives way to the wide
// shot; bad requests are refused with a reason and counted.
#include <gtest/gtest.h>

#include "direction_rig.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/operator_command.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

using fake::kFrame;
using fake::kT0;
const std::string kWho = "10.0.0.7:50122 (token)";

OperatorCommand pin(const std::string& cam) {
  return {OperatorMode::Pinned, cam};
}

// A Direction over the classroom's cam1 (the wide camera), cam2 and cam3, all connected, and
// the time and frame number the run goes on from.
struct Rig : fake::DirectionRig {
  fake::FakePeer& cam1;
  fake::FakePeer& cam2;
  fake::FakePeer& cam3;
  std::int64_t t = kT0;
  std::uint64_t k = 0;

  static roomcast::RoomConfig makeRoom() {
    auto r = fake::directionRoom();
    r.director.wide_camera = "cam1";
    return r;
  }
  Rig()
      : DirectionRig(makeRoom()),
        cam1(join(1, "cam1")),
        cam2(join(2, "cam2")),
        cam3(join(3, "cam3")) {}

  void leave(PeerId id, const std::string& cam) {
    peers.remove(id);
    registry.disconnect(cam, "gone");
    direction.onWorkerLeft(cam, fake::at(t));
  }
  void report(const std::string& cam, double rho) { DirectionRig::report(cam, k, t, rho); }
  void frame(const std::string& cam) { DirectionRig::frame(cam, k, t); }
  // `frames` frames of reports from the connected cameras with these front rhos (a negative
  // rho: no report), the on-air camera (and the programme's) sending full frames.
  void run(int frames, double rho1, double rho2, double rho3) {
    for (int j = 0; j < frames; ++j, ++k, t += kFrame) {
      if (rho1 >= 0) report("cam1", rho1);
      if (rho2 >= 0) report("cam2", rho2);
      if (rho3 >= 0) report("cam3", rho3);
      const std::string on = direction.onAir(), prog = direction.programmeCamera();
      if (!on.empty()) frame(on);
      if (!prog.empty() && prog != on) frame(prog);
    }
  }
  OperatorOutcome command(const OperatorCommand& c) {
    return direction.applyOperator(c, kWho, fake::at(t));
  }
};

}  // namespace

TEST(Operator, APinnedCameraHoldsAgainstTheDirectorsChoice) {
  Rig rig;
  rig.run(40, 0.5, 0.9, 0.6);
  ASSERT_EQ(rig.direction.onAir(), "cam2");
  ASSERT_EQ(rig.direction.operatorMode(), OperatorMode::Automatic);
  const auto out = rig.command(pin("cam3"));
  EXPECT_EQ(out.error, OperatorOutcome::Error::None);
  EXPECT_TRUE(out.cut);
  EXPECT_EQ(rig.direction.onAir(), "cam3");
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Pinned);
  EXPECT_EQ(rig.direction.pinnedCamera(), "cam3");
  ASSERT_FALSE(rig.cuts.empty());
  EXPECT_EQ(rig.cuts.back().from, "cam2");
  EXPECT_EQ(rig.cuts.back().to, "cam3");
  EXPECT_EQ(rig.cuts.back().reason, "operator");
  EXPECT_NE(rig.cuts.back().detail.find("pin cam3"), std::string::npos);
  EXPECT_NE(rig.cuts.back().detail.find(kWho), std::string::npos);
  EXPECT_EQ(rig.direction.cuts().back().reason, "operator");
  // cam3 is far worse for seconds: the director would stay on cam2, the programme stays on
  // cam3; the pinned camera is asked for full frames, cam2 no longer once cam3 feeds.
  const auto programme_cuts = rig.direction.cuts().size();
  rig.run(120, 0.5, 0.95, 0.3);
  EXPECT_EQ(rig.direction.onAir(), "cam3");
  EXPECT_EQ(rig.direction.automaticChoice(), "cam2");
  EXPECT_EQ(rig.direction.cuts().size(), programme_cuts);
  EXPECT_EQ(rig.programme.back().camera_id, "cam3");
  EXPECT_TRUE(rig.cam3.lastStreamControl()->full_frames());
  EXPECT_FALSE(rig.cam2.lastStreamControl()->full_frames());
}

TEST(Operator, TheDirectorKeepsDecidingAndAutoReturnsToItsCurrentChoice) {
  Rig rig;
  rig.run(40, 0.5, 0.9, 0.6);
  ASSERT_EQ(rig.direction.onAir(), "cam2");
  ASSERT_EQ(rig.command(pin("cam2")).error, OperatorOutcome::Error::None);
  EXPECT_FALSE(rig.direction.cuts().back().reason == "operator");  // cam2 was on air: no cut
  const auto director_cuts = rig.direction.director().cuts().size();
  const auto programme_cuts = rig.direction.cuts().size();
  // cam3 becomes clearly better: the director cuts to it underneath, the programme does not.
  rig.run(60, 0.5, 0.6, 0.95);
  EXPECT_EQ(rig.direction.automaticChoice(), "cam3");
  EXPECT_GT(rig.direction.director().cuts().size(), director_cuts);
  EXPECT_EQ(rig.direction.cuts().size(), programme_cuts);
  EXPECT_EQ(rig.direction.onAir(), "cam2");
  EXPECT_FALSE(rig.cam3.lastStreamControl()->full_frames());
  // Back to automatic: the director's current choice goes on air, cut "operator"; make before
  // break: cam2 feeds the programme until cam3's first full frame.
  const auto out = rig.command({OperatorMode::Automatic, ""});
  EXPECT_TRUE(out.cut);
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Automatic);
  EXPECT_EQ(rig.direction.onAir(), "cam3");
  EXPECT_EQ(rig.cuts.back().reason, "operator");
  EXPECT_EQ(rig.cuts.back().from, "cam2");
  EXPECT_EQ(rig.cuts.back().to, "cam3");
  EXPECT_NE(rig.cuts.back().detail.find("automatic"), std::string::npos);
  EXPECT_EQ(rig.direction.programmeCamera(), "cam2");
  EXPECT_TRUE(rig.cam2.lastStreamControl()->full_frames());
  EXPECT_TRUE(rig.cam3.lastStreamControl()->full_frames());
  rig.frame("cam3");
  EXPECT_EQ(rig.direction.programmeCamera(), "cam3");
  EXPECT_EQ(rig.programme.back().camera_id, "cam3");
  EXPECT_FALSE(rig.cam2.lastStreamControl()->full_frames());
  // The director's cuts reach the programme again, not before its minimum shot.
  const auto back_at = rig.t;
  rig.run(60, 0.5, 0.99, 0.5);
  EXPECT_EQ(rig.direction.onAir(), "cam2");
  EXPECT_NE(rig.cuts.back().reason, "operator");
  EXPECT_GE(rig.cuts.back().time_us - back_at, 0.5e6 - 1e5);
}

TEST(Operator, WideShowsTheWideCamera) {
  Rig rig;
  rig.run(40, 0.5, 0.9, 0.6);
  ASSERT_EQ(rig.direction.onAir(), "cam2");
  const auto out = rig.command({OperatorMode::Wide, ""});
  EXPECT_EQ(out.error, OperatorOutcome::Error::None);
  EXPECT_EQ(rig.direction.onAir(), "cam1");
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Wide);
  EXPECT_EQ(rig.cuts.back().reason, "operator");
  EXPECT_NE(rig.cuts.back().detail.find("wide"), std::string::npos);
  rig.run(90, 0.3, 0.95, 0.6);
  EXPECT_EQ(rig.direction.onAir(), "cam1");
  EXPECT_EQ(rig.direction.automaticChoice(), "cam2");
  // Pin from wide, then the same pin again: one cut, the second changes nothing.
  EXPECT_TRUE(rig.command(pin("cam3")).cut);
  const auto n = rig.direction.cuts().size();
  EXPECT_FALSE(rig.command(pin("cam3")).cut);
  EXPECT_EQ(rig.direction.cuts().size(), n);
}

TEST(Operator, APinnedCameraGoingOfflineFallsBackToTheWideShot) {
  Rig rig;
  rig.run(40, 0.5, 0.9, 0.6);
  ASSERT_EQ(rig.command(pin("cam3")).error, OperatorOutcome::Error::None);
  rig.run(10, 0.5, 0.9, 0.6);
  rig.leave(3, "cam3");
  EXPECT_EQ(rig.direction.onAir(), "cam1");
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Wide);  // still manual
  EXPECT_NE(rig.direction.operatorNote().find("cam3"), std::string::npos);
  EXPECT_NE(rig.cuts.back().reason, "operator");  // the editor's cut, not the operator's
  EXPECT_NE(rig.cuts.back().reason.find("went offline"), std::string::npos);
  EXPECT_EQ(rig.direction.programmeCamera(), "cam1");  // cam3 feeds nothing any more
  rig.run(30, 0.5, 0.9, -1);
  EXPECT_EQ(rig.direction.onAir(), "cam1");
  // The wide camera goes too: the director's choice.
  rig.leave(1, "cam1");
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Automatic);
  EXPECT_EQ(rig.direction.onAir(), "cam2");
}

TEST(Operator, UnknownOrOfflineCamerasAreRefusedAndChangeNothing) {
  Rig rig;
  rig.run(40, 0.5, 0.9, 0.6);
  const auto cuts = rig.direction.cuts().size();
  auto out = rig.command(pin("cam9"));
  EXPECT_EQ(out.error, OperatorOutcome::Error::UnknownCamera);
  EXPECT_NE(out.message.find("cam9"), std::string::npos);
  rig.leave(3, "cam3");
  out = rig.command(pin("cam3"));
  EXPECT_EQ(out.error, OperatorOutcome::Error::Unavailable);
  EXPECT_NE(out.message.find("offline"), std::string::npos);
  rig.leave(1, "cam1");
  out = rig.command({OperatorMode::Wide, ""});
  EXPECT_EQ(out.error, OperatorOutcome::Error::Unavailable);
  EXPECT_NE(out.message.find("wide camera cam1"), std::string::npos);
  EXPECT_EQ(rig.direction.operatorMode(), OperatorMode::Automatic);
  EXPECT_EQ(rig.direction.onAir(), "cam2");
  EXPECT_EQ(rig.direction.cuts().size(), cuts);
}

TEST(OperatorCommand, ParsesTheThreeModesAndRefusesTheRest) {
  std::string error;
  auto c = parseOperatorCommand(R"({"mode": "pin", "camera": "cam2"})", error);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->mode, OperatorMode::Pinned);
  EXPECT_EQ(c->camera, "cam2");
  ASSERT_TRUE(parseOperatorCommand(R"({"mode":"wide"})", error));
  EXPECT_EQ(parseOperatorCommand(R"({"mode":"wide"})", error)->mode, OperatorMode::Wide);
  EXPECT_EQ(parseOperatorCommand(R"({"mode":"auto"})", error)->mode, OperatorMode::Automatic);
  const std::pair<const char*, const char*> bad[] = {
      {"{mode: pin", "not JSON"},
      {"", "not JSON"},
      {R"(["pin"])", "object"},
      {R"({})", "\"mode\""},
      {R"({"mode": 3})", "\"mode\""},
      {R"({"mode": "manual"})", "unknown mode 'manual'"},
      {R"({"mode": "pin"})", "needs \"camera\""},
      {R"({"mode": "pin", "camera": ""})", "needs \"camera\""},
      {R"({"mode": "pin", "camera": 2})", "needs \"camera\""},
      {R"({"mode": "wide", "camera": "cam1"})", "with mode \"pin\" only"},
      {R"({"mode": "auto", "cam": "cam1"})", "unknown key 'cam'"},
  };
  for (const auto& [body, why] : bad) {
    error.clear();
    EXPECT_FALSE(parseOperatorCommand(body, error)) << body;
    EXPECT_NE(error.find(why), std::string::npos) << body << ": " << error;
  }
}

// Through the core: the reply's status, the counters, /api/state's operator section and cut
// list.
TEST(Operator, CoreRequestsAreAnsweredCountedAndShownInTheState) {
  auto r = fake::classroom();
  r.director.min_shot_s = 0.5;
  r.director.switch_hold_s = 0.1;
  EditorCore core(r, {}, {});
  fake::FakePeer p[3];
  const char* ids[3] = {"cam1", "cam2", "cam3"};
  for (int i = 0; i < 3; ++i) {
    core.onConnect(i + 1, p[i].link(), "a", fake::at(kT0));
    core.onMessage(i + 1, fake::workerHello(ids[i]), fake::at(kT0));
  }
  std::int64_t t = kT0;
  auto run = [&](int frames, double rho2, double rho3) {
    for (int k = 0; k < frames; ++k, t += kFrame) {
      core.onMessage(2, fake::trackReport("cam2", k, t, v1::TRACK_STATUS_TRACKING, rho2),
                     fake::at(t + 1000));
      core.onMessage(3, fake::trackReport("cam3", k, t, v1::TRACK_STATUS_TRACKING, rho3),
                     fake::at(t + 1000));
    }
  };
  run(60, 0.9, 0.6);
  ASSERT_EQ(core.onAir(), "cam2");
  using S = EditorCore::OperatorReply::Status;
  EXPECT_EQ(core.operatorRequest("{\"mode\":", kWho, fake::at(t)).status, S::BadRequest);
  EXPECT_EQ(core.operatorRequest(R"({"mode":"solo"})", kWho, fake::at(t)).status, S::BadRequest);
  const auto unknown = core.operatorRequest(R"({"mode":"pin","camera":"cam7"})", kWho, fake::at(t));
  EXPECT_EQ(unknown.status, S::UnknownCamera);
  EXPECT_NE(unknown.message.find("cam7"), std::string::npos);
  EXPECT_EQ(core.counters().operator_refused, 3u);
  EXPECT_EQ(core.counters().operator_actions, 0u);
  EXPECT_EQ(core.onAir(), "cam2");

  const auto ok = core.operatorRequest(R"({"mode":"pin","camera":"cam3"})", kWho, fake::at(t));
  EXPECT_EQ(ok.status, S::Ok);
  EXPECT_EQ(ok.operator_["mode"], "pin");
  EXPECT_EQ(core.onAir(), "cam3");
  EXPECT_EQ(core.cuts().back().reason, "operator");
  run(30, 0.95, 0.5);
  auto state = core.stateJson(fake::at(t));
  EXPECT_EQ(state["on_air"], "cam3");
  EXPECT_EQ(state["operator"]["mode"], "pin");
  EXPECT_EQ(state["operator"]["manual"], true);
  EXPECT_EQ(state["operator"]["pinned"], "cam3");
  EXPECT_EQ(state["operator"]["automatic"], "cam2");
  EXPECT_EQ(state["operator"]["by"], kWho);
  EXPECT_EQ(state["operator"]["actions"], 1);
  EXPECT_EQ(state["operator"]["refused"], 3);
  EXPECT_EQ(state["cuts"].back()["reason"], "operator");
  EXPECT_NE(state["cuts"].back()["detail"].get<std::string>().find("pin cam3"), std::string::npos);
  for (const auto& c : state["cameras"]) EXPECT_EQ(c["on_air"], c["id"] == "cam3");

  EXPECT_EQ(core.operatorRequest(R"({"mode":"auto"})", kWho, fake::at(t)).status, S::Ok);
  state = core.stateJson(fake::at(t));
  EXPECT_EQ(state["on_air"], "cam2");
  EXPECT_EQ(state["operator"]["mode"], "auto");
  EXPECT_EQ(state["operator"]["manual"], false);
}

TEST(Operator, AnEditorStartsInAutomatic) {
  EditorCore core(fake::classroom(), {}, {});
  const auto state = core.stateJson(fake::at(kT0));
  EXPECT_EQ(state["operator"]["mode"], "auto");
  EXPECT_EQ(state["operator"]["manual"], false);
  EXPECT_EQ(state["operator"]["actions"], 0);
}

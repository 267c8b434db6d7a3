// Direction on its own: the one owner of the on-air and the programme camera. A cut moves
// the programme only when the new camera's first full frame is here (make before break),
// unless the old camera is not feeding it; a departing programme camera hands over at once;
// only the programme camera's frames reach the programme, and its latency is the sink's.
#include <gtest/gtest.h>

#include "direction_rig.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

using fake::kFrame;
using fake::kT0;

// A Direction over cam2 and cam3 of the classroom, their workers connected.
struct Rig : fake::DirectionRig {
  fake::FakePeer& cam2;
  fake::FakePeer& cam3;
  Rig() : DirectionRig(fake::directionRoom()), cam2(join(2, "cam2")), cam3(join(3, "cam3")) {}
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

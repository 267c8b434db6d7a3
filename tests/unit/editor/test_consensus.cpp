// The epipolar coordinator's consensus in a four-camera room (one camera per corner): a 3-D
// head from the cameras that agree, robust when most cameras hold chairs or the other
// person; the cameras that disagree are unconfirmed and hinted at the head.
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/editor/director.hpp"
#include "roomcast/editor/epipolar_coordinator.hpp"
#include "roomcast/editor/head_track.hpp"

using roomcast::CameraModel;
using roomcast::editor::Agreement;
using roomcast::editor::CameraView;
using roomcast::editor::Director;
using roomcast::editor::DirectorParams;
using roomcast::editor::EpipolarCoordinator;
using roomcast::editor::EpipolarParams;
using roomcast::editor::HeadTrack;
using roomcast::editor::TrackObservation;
namespace v1 = roomcast::v1;

namespace {

std::vector<CameraModel> cornerCameras() {
  const cv::Size size(640, 480);
  const cv::Vec3d centre(4, 3, 1.2);
  return {roomcast::lookAtCamera("a", {0.3, 0.3, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("b", {7.7, 0.3, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("c", {7.7, 5.7, 2.5}, centre, 70, size),
          roomcast::lookAtCamera("d", {0.3, 5.7, 2.5}, centre, 70, size)};
}

EpipolarParams roomParams() {
  EpipolarParams p;
  p.floor_area_m = {0, 0, 8, 6};
  return p;
}

// What a tracker in `c` reports when it holds a round thing of radius r at X.
TrackObservation observe(const CameraModel& c, const cv::Vec3d& X, double r, std::int64_t t_us,
                         double rho = 0.9) {
  TrackObservation o;
  o.camera_id = c.id;
  o.capture_time_us = t_us;
  o.status = v1::TRACK_STATUS_TRACKING;
  const auto p = c.project(X);
  EXPECT_TRUE(p) << c.id;
  o.x_px = p->x;
  o.y_px = p->y;
  const double z = (c.R * X + c.t)[2];
  o.hx_px = r * c.K(0, 0) / z;
  o.hy_px = r * c.K(1, 1) / z;
  o.rho = rho;
  return o;
}

constexpr double kRadius = 0.1;
const cv::Vec3d kHead{4.2, 2.6, 1.7};

// Every moment of `frames` at 10 fps: all four cameras on the head at `head + t v`.
void agreeFor(EpipolarCoordinator& coord, const std::vector<CameraModel>& cams, int frames,
              const cv::Vec3d& v = {0, 0, 0}) {
  for (int f = 0; f < frames; ++f) {
    const std::int64_t t = f * 100'000;
    std::vector<TrackObservation> moment;
    for (const auto& c : cams) moment.push_back(observe(c, kHead + v * (t * 1e-6), kRadius, t));
    coord.update(t, moment);
  }
}

}  // namespace

TEST(Consensus, AgreeingCamerasPlaceTheHeadAndConfirmEachOther) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  agreeFor(coord, cams, 1);
  const auto& c = coord.consensus();
  ASSERT_TRUE(c.valid);
  EXPECT_LT(cv::norm(c.head_m - kHead), 0.02);
  EXPECT_EQ(c.agreeing.size(), 4u);
  for (const auto& cam : cams) EXPECT_EQ(coord.agreement(cam.id, 0), Agreement::Confirmed);
  // Stale: a consensus older than a second says nothing.
  EXPECT_EQ(coord.agreement("a", 2'000'000), Agreement::Unknown);
}

// The real lab's failure: three cameras hold a chair, a wall patch and the image's bottom
// edge, each somewhere else; one camera and the track of the head beat them.
TEST(Consensus, OneGoodCameraAndTheTrackBeatThreeWrongOnes) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  agreeFor(coord, cams, 5);
  const std::int64_t t = 500'000;
  std::vector<TrackObservation> moment{
      observe(cams[0], kHead, kRadius, t), observe(cams[1], {2.0, 4.5, 0.6}, 0.12, t),  // a chair
      observe(cams[2], {1.0, 1.0, 2.6}, 0.15, t),  // a dark patch near the ceiling
      observe(cams[3], {6.5, 1.5, 0.1}, 0.1, t)};  // something on the floor
  const auto hints = coord.update(t, moment);
  const auto& c = coord.consensus();
  ASSERT_TRUE(c.valid);
  EXPECT_TRUE(c.continues_track);
  ASSERT_EQ(c.agreeing, std::vector<std::string>{"a"});
  EXPECT_LT(cv::norm(c.head_m - kHead), 0.15);
  EXPECT_EQ(coord.agreement("a", t), Agreement::Confirmed);
  for (const char* wrong : {"b", "c", "d"}) {
    EXPECT_EQ(coord.agreement(wrong, t), Agreement::Unconfirmed) << wrong;
    bool hinted = false;
    for (const auto& h : hints) {
      if (h.camera_id() != wrong) continue;
      hinted = true;
      const auto truth = cams[wrong[0] - 'a'].project(kHead);
      EXPECT_EQ(h.kind(), v1::ReinitHint::KIND_POINT);
      EXPECT_NEAR(h.x_px(), truth->x, 25) << wrong;
      EXPECT_NEAR(h.y_px(), truth->y, 25) << wrong;
      // One camera and the track placed the head: the usual fraction, not most of the samples
      // (the track may have drifted); two other agreeing cameras move most (see below).
      EXPECT_FLOAT_EQ(h.fraction(), 0.3f);
    }
    EXPECT_TRUE(hinted) << wrong;
  }
}

// Without a track, wrong cameras that do not agree with each other place no head: a chair
// seen by two cameras is at a chair's height, a ceiling patch above any head.
TEST(Consensus, ChairsAndCeilingPatchesAreNoHead) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  const cv::Vec3d chair{2.0, 4.5, 0.6}, patch{6.0, 5.0, 2.7};
  coord.update(0, {observe(cams[0], chair, 0.12, 0), observe(cams[1], chair, 0.12, 0)});
  EXPECT_FALSE(coord.consensus().valid);
  coord.update(0, {observe(cams[2], patch, 0.1, 0), observe(cams[3], patch, 0.1, 0)});
  EXPECT_FALSE(coord.consensus().valid);
  // Outside the floor area, or of a size no head has at its depth.
  EpipolarCoordinator other(roomParams(), cams);
  const cv::Vec3d outside{9.5, 3, 1.7};
  other.update(0, {observe(cams[1], outside, 0.1, 0), observe(cams[2], outside, 0.1, 0)});
  EXPECT_FALSE(other.consensus().valid);
  other.update(0, {observe(cams[0], kHead, 0.45, 0), observe(cams[1], kHead, 0.45, 0)});
  EXPECT_FALSE(other.consensus().valid);
  EXPECT_EQ(other.agreement("a", 0), Agreement::Unknown);
}

// Two wrong cameras that agree in 3-D (both hold the other person, at a head's height):
// the track's continuity decides for the camera that keeps the lecturer.
TEST(Consensus, TheTrackOutweighsTwoCamerasOnTheOtherPerson) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  agreeFor(coord, cams, 5);
  const cv::Vec3d other{5.8, 3.8, 1.6};
  const std::int64_t t = 500'000;
  coord.update(t, {observe(cams[0], kHead, kRadius, t), observe(cams[1], other, kRadius, t),
                   observe(cams[2], other, kRadius, t)});
  const auto& c = coord.consensus();
  ASSERT_TRUE(c.valid);
  EXPECT_EQ(c.agreeing, std::vector<std::string>{"a"});
  EXPECT_EQ(coord.agreement("b", t), Agreement::Unconfirmed);
  EXPECT_EQ(coord.agreement("c", t), Agreement::Unconfirmed);
}

// Three cameras agree, the fourth holds a chair: it is hinted with most of its samples.
TEST(Consensus, TwoOtherAgreeingCamerasMoveMostSamples) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  const std::int64_t t = 0;
  const auto hints = coord.update(
      t, {observe(cams[0], kHead, kRadius, t), observe(cams[1], kHead, kRadius, t),
          observe(cams[2], kHead, kRadius, t), observe(cams[3], {2.0, 4.5, 0.6}, 0.12, t)});
  ASSERT_EQ(hints.size(), 1u);
  EXPECT_EQ(hints[0].camera_id(), "d");
  EXPECT_FLOAT_EQ(hints[0].fraction(), 0.7f);
}

// A hypothesis other than E[S] can carry the consensus: the tracker's second cluster is on
// the head while E[S] holds a look-alike; the camera stays unconfirmed (E[S] goes on air).
TEST(Consensus, ASecondHypothesisCanAgree) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  auto a = observe(cams[0], kHead, kRadius, 0);
  auto b = observe(cams[1], {2.0, 4.5, 0.6}, 0.12, 0);
  const auto right = observe(cams[1], kHead, kRadius, 0);
  b.hypotheses.push_back({right.x_px, right.y_px, right.hx_px, right.hy_px, 0.3, 0.8});
  coord.update(0, {a, b});
  ASSERT_TRUE(coord.consensus().valid);
  EXPECT_EQ(coord.consensus().agreeing.size(), 2u);
  EXPECT_EQ(coord.agreement("a", 0), Agreement::Confirmed);
  EXPECT_EQ(coord.agreement("b", 0), Agreement::Unconfirmed);
}

// The track follows a walking head, and forgets it after its timeout.
TEST(Consensus, HeadTrackFollowsAWalkAndTimesOut) {
  HeadTrack track;
  const cv::Vec3d v{1.2, -0.4, 0};
  for (int f = 0; f <= 20; ++f) track.update(f * 100'000, kHead + v * (f * 0.1), 0.03);
  const auto p = track.predict(2'100'000);
  ASSERT_TRUE(p);
  EXPECT_LT(cv::norm(*p - (kHead + v * 2.1)), 0.05);
  EXPECT_LT(cv::norm(track.velocity() - v), 0.1);
  EXPECT_FALSE(track.predict(2'000'000 + 2'100'000));
  EXPECT_FALSE(track.update(1'000'000, kHead, 0.03));  // older than the newest
  EXPECT_FALSE(track.update(2'200'000, {std::nan(""), 0, 0}, 0.03));
}

// A walking lecturer seen by one camera only (the others search) keeps the track alive
// along that camera's ray.
TEST(Consensus, OneCameraKeepsTheTrackAlive) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  const cv::Vec3d v{0.8, 0.3, 0};
  agreeFor(coord, cams, 5, v);
  for (int f = 5; f < 15; ++f) {
    const std::int64_t t = f * 100'000;
    auto searching = observe(cams[1], kHead, kRadius, t);
    searching.status = v1::TRACK_STATUS_SEARCHING;
    coord.update(t, {observe(cams[0], kHead + v * (t * 1e-6), kRadius, t), searching});
    ASSERT_TRUE(coord.consensus().valid) << f;
    EXPECT_EQ(coord.agreement("a", t), Agreement::Confirmed);
  }
  EXPECT_LT(cv::norm(coord.consensus().head_m - (kHead + v * 1.4)), 0.25);
}

// The director keeps an unconfirmed camera off air while a confirmed one tracks, and lets
// it count when no camera is confirmed.
TEST(Consensus, DirectorKeepsUnconfirmedCamerasOffAir) {
  DirectorParams p;
  p.min_shot_s = 0;
  p.switch_hold_s = 0;
  Director d(p, {"a", "b"});
  auto views = [](bool b_unconfirmed, bool a_tracking) {
    return std::vector<CameraView>{{"a", true, a_tracking, 0.6, false, false},
                                   {"b", true, true, 0.95, false, b_unconfirmed}};
  };
  for (int i = 0; i < 5; ++i) d.update(i * 100'000, views(true, true));
  EXPECT_EQ(d.onAir(), "a");
  // a stops tracking: b (unconfirmed, but nothing better) counts again.
  for (int i = 5; i < 20; ++i) d.update(i * 100'000, views(true, false));
  EXPECT_EQ(d.onAir(), "b");
}

// Unsynchronised cameras: a moment often holds one camera. A camera alone in its moment and
// off the track is judged against the track's prediction; the others keep their verdicts.
TEST(Consensus, CamerasAloneInTheirMomentAreJudgedAgainstTheTrack) {
  const auto cams = cornerCameras();
  EpipolarCoordinator coord(roomParams(), cams);
  agreeFor(coord, cams, 5);
  const std::int64_t t = 500'000;
  // b alone, on a chair well off its line of sight to the head.
  coord.update(t, {observe(cams[1], {6.5, 4.8, 0.6}, 0.12, t)});
  ASSERT_TRUE(coord.consensus().valid);
  EXPECT_TRUE(coord.consensus().agreeing.empty());
  EXPECT_EQ(coord.agreement("b", t), Agreement::Unconfirmed);
  EXPECT_EQ(coord.agreement("a", t), Agreement::Confirmed);                  // from its last moment
  coord.update(t + 10'000, {observe(cams[0], kHead, kRadius, t + 10'000)});  // a alone, on him
  EXPECT_EQ(coord.agreement("a", t + 10'000), Agreement::Confirmed);
  EXPECT_EQ(coord.agreement("b", t + 10'000), Agreement::Unconfirmed);
  // A verdict older than a second says nothing.
  EXPECT_EQ(coord.agreement("c", 2'000'000), Agreement::Unknown);
}

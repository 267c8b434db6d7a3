// The epipolar coordinator on the example classroom's calibrated cameras: a lost camera is
// told where the head must be, from what the tracking cameras see.
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/epipolar_coordinator.hpp"

using roomcast::CameraModel;
using roomcast::editor::EpipolarCoordinator;
using roomcast::editor::EpipolarParams;
using roomcast::editor::TrackObservation;
namespace v1 = roomcast::v1;

namespace {

std::vector<CameraModel> classroomCameras() {
  const auto room =
      roomcast::loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  std::vector<CameraModel> cams;
  for (const auto& c : room.cameras) cams.push_back(roomcast::cameraModel(room, c));
  return cams;
}

const CameraModel& cam(const std::vector<CameraModel>& cams, const std::string& id) {
  for (const auto& c : cams)
    if (c.id == id) return c;
  throw std::runtime_error("no camera " + id);
}

// The observation a perfect tracker in `c` would report for a head of radius r at X.
TrackObservation observe(const CameraModel& c, const cv::Vec3d& X, double r, v1::TrackStatus st,
                         std::int64_t t_us) {
  TrackObservation o;
  o.camera_id = c.id;
  o.capture_time_us = t_us;
  o.status = st;
  const auto p = c.project(X);
  o.x_px = p->x;
  o.y_px = p->y;
  const double z = (c.R * X + c.t)[2];
  o.hx_px = r * c.K(0, 0) / z;
  o.hy_px = r * c.K(1, 1) / z;
  return o;
}

const cv::Vec3d kHead{3.6, 1.8, 1.65};
constexpr double kRadius = 0.11;

}  // namespace

TEST(EpipolarCoordinator, OneTrackerGivesTheEpipolarLineThroughTheHead) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  const auto hints = coord.update(
      1'000'000, {observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 999'000),
                  observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_LOST, 1'000'000)});
  ASSERT_EQ(hints.size(), 1u);
  const auto& h = hints[0];
  EXPECT_EQ(h.camera_id(), "cam3");
  EXPECT_EQ(h.kind(), v1::ReinitHint::KIND_LINE);
  EXPECT_EQ(h.ref_capture_time_us(), 999'000);
  ASSERT_EQ(h.from_cameras_size(), 1);
  EXPECT_EQ(h.from_cameras(0), "cam2");
  EXPECT_NEAR(h.line_a() * h.line_a() + h.line_b() * h.line_b(), 1.0, 1e-9);
  const auto truth = cam(cams, "cam3").project(kHead);
  EXPECT_LT(std::abs(h.line_a() * truth->x + h.line_b() * truth->y + h.line_c()), 0.5);
  EXPECT_FLOAT_EQ(h.fraction(), 0.3f);
  EXPECT_FLOAT_EQ(h.line_sigma_px(), 6.0f);
}

TEST(EpipolarCoordinator, TwoTrackersGiveTheReprojectedPointWithSizeAndCovariance) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  const auto hints =
      coord.update(0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                       observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                       observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_SEARCHING, 0)});
  ASSERT_EQ(hints.size(), 1u);
  const auto& h = hints[0];
  EXPECT_EQ(h.kind(), v1::ReinitHint::KIND_POINT);
  const auto want = observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  EXPECT_NEAR(h.x_px(), want.x_px, 0.5);
  EXPECT_NEAR(h.y_px(), want.y_px, 0.5);
  EXPECT_NEAR(h.hx_px(), want.hx_px, 0.5);
  EXPECT_NEAR(h.hy_px(), want.hy_px, 0.5);
  // A covariance: positive definite, of the order of the trackers' uncertainty.
  EXPECT_GT(h.cov_xx(), 0);
  EXPECT_GT(h.cov_yy(), 0);
  EXPECT_GT(h.cov_xx() * h.cov_yy() - h.cov_xy() * h.cov_xy(), 0);
  EXPECT_LT(std::sqrt(h.cov_xx()), 60);
  EXPECT_EQ(h.from_cameras_size(), 2);
}

TEST(EpipolarCoordinator, DisagreeingTrackersWidenTheCovariance) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  auto a = observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  auto b = observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  const auto good = coord.hintFor("cam3", {a, b});
  b.y_px += 25;  // one tracker is off
  const auto bad = coord.hintFor("cam3", {a, b});
  ASSERT_TRUE(good && bad);
  EXPECT_GT(bad->cov_xx() + bad->cov_yy(), 2 * (good->cov_xx() + good->cov_yy()));
}

TEST(EpipolarCoordinator, RateLimitedPerCamera) {
  const auto cams = classroomCameras();
  EpipolarParams p;
  p.hint_rate_hz = 10;
  EpipolarCoordinator coord(p, cams);
  auto moment = [&](std::int64_t t) {
    return std::vector<TrackObservation>{
        observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, t),
        observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_LOST, t),
        observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_LOST, t)};
  };
  int sent = 0;
  for (std::int64_t t = 0; t < 1'000'000; t += 33'333)
    sent += static_cast<int>(coord.update(t, moment(t)).size());
  // 10 Hz for each of the two lost cameras over one second.
  EXPECT_GE(sent, 18);
  EXPECT_LE(sent, 22);
  EXPECT_EQ(coord.hintsSent(), static_cast<std::uint64_t>(sent));
}

TEST(EpipolarCoordinator, NoHintsWhenDisabledOrNobodyTracks) {
  const auto cams = classroomCameras();
  EpipolarParams off;
  off.enabled = false;
  EpipolarCoordinator disabled(off, cams);
  EXPECT_TRUE(
      disabled
          .update(0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                      observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_LOST, 0)})
          .empty());
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  EXPECT_TRUE(
      coord
          .update(0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_LOST, 0),
                      observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_SEARCHING, 0)})
          .empty());
  // Tracking cameras need no hint.
  EXPECT_TRUE(
      coord
          .update(0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                      observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)})
          .empty());
}

TEST(EpipolarCoordinator, NoPointHintOutsideTheLostCamerasView) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  // A point behind cam1 (cam1 looks towards -y from y = 5.8): cam2 and cam3 see it.
  const cv::Vec3d behind{4.0, 5.95, 1.6};
  const auto h = coord.hintFor(
      "cam1", {observe(cam(cams, "cam2"), behind, kRadius, v1::TRACK_STATUS_TRACKING, 0),
               observe(cam(cams, "cam3"), behind, kRadius, v1::TRACK_STATUS_TRACKING, 0)});
  if (h) {
    EXPECT_NE(h->kind(), v1::ReinitHint::KIND_POINT);
  }
  EXPECT_FALSE(coord.hintFor(
      "nope", {observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)}));
}

TEST(EpipolarCoordinator, NonFiniteEstimatesAreIgnored) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  auto a = observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  a.x_px = std::nan("");
  EXPECT_FALSE(coord.hintFor("cam3", {a}));
}

// A camera that tracks, but far from where two agreeing cameras put the head (it settled on
// a look-alike while the head was hidden from it), is hinted at the reprojected head; a
// camera that agrees with them is not, and neither is one when the others disagree.
TEST(EpipolarCoordinator, TrackingCameraThatDisagreesWithTheOthersIsHinted) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  auto wrong = observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  wrong.x_px -= 120;  // the look-alike, 120 px to the left
  const auto hints = coord.update(
      0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0), wrong,
          observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)});
  ASSERT_EQ(hints.size(), 1u);
  EXPECT_EQ(hints[0].camera_id(), "cam2");
  EXPECT_EQ(hints[0].kind(), v1::ReinitHint::KIND_POINT);
  const auto truth = cam(cams, "cam2").project(kHead);
  EXPECT_NEAR(hints[0].x_px(), truth->x, 1.0);
  EXPECT_NEAR(hints[0].y_px(), truth->y, 1.0);

  EpipolarCoordinator agreeing(EpipolarParams{}, cams);
  EXPECT_TRUE(
      agreeing
          .update(0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                      observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0),
                      observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)})
          .empty());

  // Only one other camera: nobody can tell which of the two is right.
  EpipolarCoordinator two(EpipolarParams{}, cams);
  EXPECT_TRUE(
      two.update(0,
                 {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0), wrong})
          .empty());

  EpipolarParams off;
  off.disagreement_sigmas = 0;
  EpipolarCoordinator disabled(off, cams);
  EXPECT_TRUE(
      disabled
          .update(0,
                  {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0), wrong,
                   observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)})
          .empty());
}

// The disagreement hint moves most of the samples (a look-alike and the target may score
// alike), a lost camera's hint the configured fraction.
TEST(EpipolarCoordinator, DisagreementHintMovesMostSamples) {
  const auto cams = classroomCameras();
  EpipolarCoordinator coord(EpipolarParams{}, cams);
  auto wrong = observe(cam(cams, "cam2"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0);
  wrong.x_px -= 120;
  const auto hints = coord.update(
      0, {observe(cam(cams, "cam1"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0), wrong,
          observe(cam(cams, "cam3"), kHead, kRadius, v1::TRACK_STATUS_TRACKING, 0)});
  ASSERT_EQ(hints.size(), 1u);
  EXPECT_FLOAT_EQ(hints[0].fraction(), 0.7f);
}

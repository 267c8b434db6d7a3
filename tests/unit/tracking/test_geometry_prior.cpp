// The geometry cue: a hypothesis's size implies its depth, and so a 3-D place; a chair, a
// ceiling patch or an image corner is no head, whatever its colour.
#include <cmath>

#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/geometry_prior.hpp"
#include "roomcast/tracking/tracker.hpp"

using roomcast::CameraModel;
using roomcast::tracking::Ellipse;
using roomcast::tracking::GeometryPrior;
using roomcast::tracking::HeadGeometry;

namespace {

const cv::Size kSize(320, 240);

CameraModel wallCamera() {
  return roomcast::lookAtCamera("c", {0.2, 3.0, 2.4}, {4.0, 3.0, 1.2}, 60, kSize);
}

HeadGeometry room() {
  HeadGeometry g;
  g.floor_area_m = {0, 0, 8, 6};
  return g;
}

// The ellipse a head (or anything round) of radius r at X makes in `c`.
Ellipse seen(const CameraModel& c, const cv::Vec3d& X, double r) {
  const auto p = c.project(X);
  const double z = (c.R * X + c.t)[2];
  return {p->x, p->y, r * c.K(0, 0) / z, r * c.K(1, 1) / z};
}

}  // namespace

TEST(GeometryPrior, HeadsAreWhereHeadsCanBe) {
  const CameraModel cam = wallCamera();
  const GeometryPrior prior(cam, room());
  EXPECT_DOUBLE_EQ(prior.distanceM(seen(cam, {4.0, 3.0, 1.7}, 0.1)), 0.0);
  EXPECT_DOUBLE_EQ(prior.logWeight(seen(cam, {4.0, 3.0, 1.7}, 0.1)), 0.0);
  EXPECT_DOUBLE_EQ(prior.distanceM(seen(cam, {3.0, 2.0, 1.1}, 0.09)), 0.0);  // seated
  // A chair back at 0.4 m in the middle of the image: one view cannot tell it from a smaller
  // head nearer the camera (the radius range spans a factor of four in depth); that is the
  // person cues' and the editor's consensus's job.
  EXPECT_DOUBLE_EQ(prior.distanceM(seen(cam, {3.0, 3.5, 0.4}, 0.1)), 0.0);
  // A dark patch by the ceiling: the ray rises, every depth is above any head.
  EXPECT_GT(prior.distanceM(seen(cam, {6.0, 3.4, 2.55}, 0.1)), 0.25);
  EXPECT_LT(prior.logWeight(seen(cam, {6.0, 3.4, 2.55}, 0.1)), -2.0);
  // A blob so small it would be far outside the room.
  EXPECT_GT(prior.distanceM({160, 120, 1.5, 1.5}), 1.0);
  // Degenerate input is infinitely far, never a NaN.
  EXPECT_TRUE(std::isinf(prior.distanceM({std::nan(""), 120, 10, 10})));
  EXPECT_TRUE(std::isinf(prior.distanceM({160, 120, 0, 0})));
  EXPECT_LT(prior.logWeight({160, 120, 0, 0}), -1e5);
}

// Two blobs of the model's colours and size: one at a head's height, one (the better
// colour match) a dark patch by the ceiling. With the geometry cue the tracker settles on
// the head; without it on the patch.
TEST(GeometryPrior, TheTrackerPrefersTheHeadToABetterColouredCeilingPatch) {
  const CameraModel cam = wallCamera();
  const Ellipse head = seen(cam, {4.0, 2.2, 1.6}, 0.11);
  Ellipse chair = seen(cam, {6.0, 3.8, 2.55}, 0.11);
  chair.hx = head.hx;  // the same size in the image: only the place differs
  chair.hy = head.hy;
  blob::Scene scene;
  const cv::Mat bg = blob::background(kSize, 3);
  auto frame = [&](cv::RNG& rng) {
    cv::Mat img = bg.clone();
    blob::drawHead(img, chair);
    blob::drawHead(img, head);
    // The head's face a little off the model's colour (another light).
    cv::Mat face = img(cv::Rect(cvRound(head.x - head.hx), cvRound(head.y - head.hy),
                                cvRound(2 * head.hx), cvRound(2 * head.hy)) &
                       cv::Rect(0, 0, kSize.width, kSize.height));
    face += cv::Scalar(8, 4, 0);
    blob::addNoise(img, rng);
    return img;
  };
  cv::Mat enrol = bg.clone();
  blob::drawHead(enrol, chair);
  roomcast::tracking::TargetModel model;
  ASSERT_TRUE(roomcast::tracking::makeTargetModel("front", enrol, chair, {}, model));
  roomcast::tracking::Tracker::Params params;
  params.motion_evidence_width_px = 0;  // the blobs never move: this test is of geometry alone
  for (const bool with_prior : {false, true}) {
    auto tracker = roomcast::tracking::Tracker::create(params, {model});
    if (with_prior) tracker->setGeometry(GeometryPrior(cam, room()));
    ASSERT_TRUE(tracker->initAround({head, chair}, 4.0));
    cv::RNG rng(5);
    roomcast::tracking::TrackResult r;
    for (int i = 0; i < 40; ++i) r = tracker->update(frame(rng));
    const Ellipse on = r.estimate.ellipse();
    const double to_head = std::hypot(on.x - head.x, on.y - head.y);
    const double to_chair = std::hypot(on.x - chair.x, on.y - chair.y);
    if (with_prior) {
      EXPECT_LT(to_head, 0.5 * head.hx) << "with the prior";
      EXPECT_DOUBLE_EQ(r.geometry_distance_m, 0.0);
    } else {
      EXPECT_LT(to_chair, 0.5 * head.hx) << "without the prior";
      EXPECT_DOUBLE_EQ(r.geometry_distance_m, -1.0);
    }
  }
}

// A lock where no head can be is no lock: after evidence_timeout_s the tracker says
// `searching`, even with the motion cue off; without the geometry cue it keeps `tracking`.
TEST(GeometryPrior, ALockWhereNoHeadCanBeTimesOut) {
  const CameraModel cam = wallCamera();
  const Ellipse patch = seen(cam, {6.0, 3.8, 2.55}, 0.11);
  const cv::Mat bg = blob::background(kSize, 3);
  cv::Mat img = bg.clone();
  blob::drawHead(img, patch);
  roomcast::tracking::TargetModel model;
  ASSERT_TRUE(roomcast::tracking::makeTargetModel("front", img, patch, {}, model));
  roomcast::tracking::Tracker::Params params;
  params.motion_evidence_width_px = 0;
  params.evidence_timeout_s = 1.0;
  for (const bool with_prior : {false, true}) {
    auto tracker = roomcast::tracking::Tracker::create(params, {model});
    if (with_prior) tracker->setGeometry(GeometryPrior(cam, room()));
    ASSERT_TRUE(tracker->initAround({patch}, 2.0));
    cv::RNG rng(8);
    std::vector<roomcast::tracking::TrackStatus> status;
    for (int i = 0; i < 60; ++i) {  // 2 s at 30 fps
      cv::Mat f = img.clone();
      blob::addNoise(f, rng);
      status.push_back(tracker->update(f, i / 30.0).status);
    }
    EXPECT_EQ(status[10], roomcast::tracking::TrackStatus::Tracking) << with_prior;
    EXPECT_EQ(status.back(), with_prior ? roomcast::tracking::TrackStatus::Searching
                                        : roomcast::tracking::TrackStatus::Tracking)
        << with_prior;
  }
}

// The model learner's guards in a four-camera room (one camera per corner, as the consensus
// test): a camera learns its own model only where the consensus of the other cameras places
// the head, with person evidence there, while it does not track something else, and while no
// other head is near it in its image.
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/editor/epipolar_coordinator.hpp"
#include "roomcast/editor/model_learner.hpp"

using roomcast::CameraModel;
using roomcast::LearningSection;
using roomcast::editor::Agreement;
using roomcast::editor::EpipolarCoordinator;
using roomcast::editor::EpipolarParams;
using roomcast::editor::ModelLearner;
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

constexpr double kRadius = 0.1;
const cv::Vec3d kHead{4.2, 2.6, 1.7};

TrackObservation observe(const CameraModel& c, const cv::Vec3d& X, std::int64_t t_us) {
  TrackObservation o;
  o.camera_id = c.id;
  o.capture_time_us = t_us;
  o.status = v1::TRACK_STATUS_TRACKING;
  const auto p = c.project(X);
  EXPECT_TRUE(p) << c.id;
  o.x_px = p->x;
  o.y_px = p->y;
  const double z = (c.R * X + c.t)[2];
  o.hx_px = kRadius * c.K(0, 0) / z;
  o.hy_px = kRadius * c.K(1, 1) / z;
  o.rho = 0.9;
  return o;
}

v1::TargetModel model(const std::string& view, int hot_bin) {
  v1::TargetModel m;
  m.set_view(view);
  m.set_bins_c0(2);
  m.set_bins_c1(2);
  m.set_bins_c2(2);
  m.set_color_space("bgr");
  for (int i = 0; i < 8; ++i) m.add_histogram(i == hot_bin ? 0.65f : 0.05f);
  m.set_hx_px(10);
  m.set_hy_px(12);
  return m;
}

LearningSection params() {
  LearningSection p;
  p.min_frames = 5;
  p.min_span_s = 0.35;
  p.sample_hz = 10;
  return p;
}

// The room: a, b and c track the head; d searches (its colours do not match the enrolled
// model). `hypotheses_at`: a and b also hold a cluster there (the other person).
struct Room {
  std::vector<CameraModel> cams = cornerCameras();
  EpipolarCoordinator coord{[] {
                              EpipolarParams p;
                              p.floor_area_m = {0, 0, 8, 6};
                              return p;
                            }(),
                            cams};
  std::int64_t t_us = 0;
  std::uint64_t seq = 0;

  // One moment; d is tracking at `d_at` when given, else searching.
  void step(std::optional<cv::Vec3d> d_at = std::nullopt,
            std::optional<cv::Vec3d> other = std::nullopt) {
    t_us += 100'000;
    ++seq;
    std::vector<TrackObservation> moment;
    for (int i = 0; i < 3; ++i) {
      moment.push_back(observe(cams[i], kHead, t_us));
      if (other && i < 2) {
        const auto o = observe(cams[i], *other, t_us);
        moment.back().hypotheses.push_back({o.x_px, o.y_px, o.hx_px, o.hy_px, 0.3, 0.8});
      }
    }
    TrackObservation d = observe(cams[3], d_at.value_or(kHead), t_us);
    if (!d_at) d.status = v1::TRACK_STATUS_SEARCHING;
    moment.push_back(d);
    coord.update(t_us, moment);
  }

  ModelLearner::Moment momentOfD(v1::TrackReport& report) const {
    report.set_camera_id("d");
    report.set_seq(seq);
    report.set_status(coord.consensus().cameras.count("d") &&
                              coord.agreement("d", t_us) != Agreement::Unknown
                          ? v1::TRACK_STATUS_TRACKING
                          : v1::TRACK_STATUS_SEARCHING);
    ModelLearner::Moment m;
    m.camera = "d";
    m.report = &report;
    m.image = cams[3].image_size;
    m.centre_m = cams[3].centre();
    m.agreement = coord.agreement("d", t_us);
    m.head = coord.headIn("d", 0.1);
    for (const auto& o : coord.consensus().other_heads_m)
      if (auto p = coord.project("d", o)) m.other_heads_px.push_back(*p);
    m.head_m = coord.consensus().head_m;
    m.velocity_m_s = coord.track().velocity();
    // Camera b sees the face: the person faces b, so d (across the room) sees the back; a
    // sees a side, and its front rho is lower.
    m.agreeing.push_back({cams[0].centre(), "side", 0.6});
    m.agreeing.push_back({cams[1].centre(), "front", 0.9});
    m.now_us = t_us;
    return m;
  }
};

v1::ModelSampleResult answer(const v1::ModelSample& s, float evidence, int hot_bin = 3) {
  v1::ModelSampleResult r;
  r.set_camera_id(s.camera_id());
  r.set_id(s.id());
  r.set_seq(s.seq());
  *r.mutable_model() = model(s.view(), hot_bin);
  r.mutable_model()->set_hx_px(s.hx_px());
  r.mutable_model()->set_hy_px(s.hy_px());
  r.set_person_evidence(evidence);
  return r;
}

}  // namespace

TEST(ModelLearner, ASearchingCameraLearnsWhereTheOthersPlaceTheHead) {
  Room room;
  ModelLearner learner(params(), {model("front", 0), model("back", 1)});
  std::optional<v1::TargetModel> learnt;
  int asked = 0;
  for (int f = 0; f < 20 && !learnt; ++f) {
    room.step();
    v1::TrackReport report;
    auto sample = learner.propose(room.momentOfD(report), room.coord.consensus());
    if (!sample) continue;
    ++asked;
    // At the head's projection into d, of its size there.
    const auto p = room.cams[3].project(kHead);
    EXPECT_NEAR(sample->x_px(), p->x, 3.0);
    EXPECT_NEAR(sample->y_px(), p->y, 3.0);
    const double z = (room.cams[3].R * kHead + room.cams[3].t)[2];
    EXPECT_NEAR(sample->hx_px(), kRadius * room.cams[3].K(0, 0) / z, 2.0);
    EXPECT_EQ(sample->view(), "back");  // the person faces camera b
    std::string log;
    learnt = learner.onResult("d", answer(*sample, 0.6), room.t_us, log);
    if (learnt) EXPECT_NE(log.find("back"), std::string::npos) << log;
  }
  ASSERT_TRUE(learnt);
  EXPECT_EQ(asked, 5);
  EXPECT_EQ(learnt->view(), "back");
  EXPECT_NEAR(learnt->histogram(3), 0.65, 1e-5);  // the camera's own colours
  const auto set =
      roomcast::editor::mergeModels({model("front", 0), model("back", 1)}, learner.learnt("d"));
  ASSERT_EQ(set.size(), 2u);
  EXPECT_EQ(set[0].view(), "front");
  EXPECT_NEAR(set[1].histogram(3), 0.65, 1e-5);
  const auto state = learner.stateJson("d");
  EXPECT_EQ(state["views"]["back"]["frames"], 5);
  EXPECT_EQ(state["learnt"][0], "back");
}

TEST(ModelLearner, NoSampleFromAnUnconfirmedCamera) {
  Room room;
  ModelLearner learner(params(), {model("front", 0)});
  const cv::Vec3d chair{1.5, 4.5, 1.0};  // d holds a chair 3 m from the head
  for (int f = 0; f < 20; ++f) {
    room.step(chair);
    v1::TrackReport report;
    report.mutable_estimate()->set_x_px(100);
    ASSERT_EQ(room.coord.agreement("d", room.t_us), Agreement::Unconfirmed);
    EXPECT_FALSE(learner.propose(room.momentOfD(report), room.coord.consensus()));
  }
  EXPECT_EQ(learner.refused("unconfirmed"), 20u);
  EXPECT_EQ(learner.samplesAsked(), 0u);
}

TEST(ModelLearner, NoSampleWithAnotherHeadNearInTheImage) {
  Room room;
  ModelLearner learner(params(), {model("front", 0)});
  // The other person 0.7 m in front of the lecturer as d sees it: a and b hold both.
  const cv::Vec3d to_d = cv::normalize(room.cams[3].centre() - kHead);
  const cv::Vec3d other = kHead + 0.7 * to_d;
  for (int f = 0; f < 20; ++f) {
    room.step(std::nullopt, other);
    v1::TrackReport report;
    ASSERT_FALSE(room.coord.consensus().other_heads_m.empty()) << "frame " << f;
    EXPECT_FALSE(learner.propose(room.momentOfD(report), room.coord.consensus()));
  }
  EXPECT_EQ(learner.refused("occluder"), 20u);
  // Once the other person has gone, d learns.
  room.step();
  v1::TrackReport report;
  EXPECT_TRUE(learner.propose(room.momentOfD(report), room.coord.consensus()));
}

TEST(ModelLearner, SamplesWithoutPersonEvidenceAreRefused) {
  Room room;
  ModelLearner learner(params(), {model("front", 0)});
  for (int f = 0; f < 30; ++f) {
    room.step();
    v1::TrackReport report;
    auto sample = learner.propose(room.momentOfD(report), room.coord.consensus());
    if (!sample) continue;
    std::string log;
    // -1: the worker's motion cue is unavailable; 0.05: nothing moved there.
    EXPECT_FALSE(learner.onResult("d", answer(*sample, f % 2 ? -1.0f : 0.05f), room.t_us, log));
  }
  EXPECT_GT(learner.refused("no person evidence"), 5u);
  EXPECT_TRUE(learner.learnt("d").empty());
}

TEST(ModelLearner, NoSampleWithoutAConsensusOfOtherCameras) {
  Room room;
  ModelLearner learner(params(), {model("front", 0)});
  v1::TrackReport report;
  // Before any moment: no consensus.
  EXPECT_FALSE(learner.propose(room.momentOfD(report), room.coord.consensus()));
  EXPECT_EQ(learner.refused("no consensus"), 1u);
  // A result nobody asked for is not learnt from.
  v1::ModelSample fake;
  fake.set_camera_id("d");
  fake.set_id(77);
  fake.set_view("front");
  std::string log;
  EXPECT_FALSE(learner.onResult("d", answer(fake, 0.9f), 0, log));
  EXPECT_EQ(learner.refused("unasked"), 1u);
}

TEST(ModelLearner, AHeadHalfOutsideTheImageIsNotSampled) {
  Room room;
  ModelLearner learner(params(), {model("front", 0)});
  room.step();
  v1::TrackReport report;
  ModelLearner::Moment m = room.momentOfD(report);
  m.head->x_px = 3;  // the box reaches past the left edge
  EXPECT_FALSE(learner.propose(m, room.coord.consensus()));
  EXPECT_EQ(learner.refused("outside the image"), 1u);
}

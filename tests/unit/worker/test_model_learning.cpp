// Enrol once, the room learns: a camera whose white balance differs from the enrolling
// camera's cannot track with the enrolled models, and can with the model the editor's
// ModelLearner learns from the samples its worker takes (takeModelSample) where the head is.
// The synthetic classroom's cam2; its frames rendered once as enrolled (the room's colours)
// and once with another white balance. The consensus's head is the ground truth here (the
// editor's own geometry is tested in tests/unit/editor/test_model_learner.cpp).
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/editor/model_learner.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"
#include "roomcast/worker/worker_protocol.hpp"

using namespace roomcast;
namespace editor = roomcast::editor;

namespace {

constexpr int kCamera = 1;  // cam2

struct Clip {
  RoomConfig room = loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  tracking::Tracker::Params params = tracking::paramsFromSection(room.tracker);
};

// Front/side/back models enrolled from the room's own colours (as roomcast-enroll would).
std::vector<tracking::TargetModel> enrolled(const Clip& clip) {
  const SyntheticScene scene(clip.room, 1);
  std::vector<tracking::TargetModel> out;
  cv::Mat image;
  for (std::int64_t f = 0; f < scene.frameCount() && out.size() < 1; f += 5) {
    const CameraTruth ct = scene.truth(f).cameras[kCamera];
    if (ct.visible_fraction < 0.98 || ct.face_angle_deg > 30 || !ct.face_visible) continue;
    scene.render(f, kCamera, image);
    tracking::TargetModel m;
    if (tracking::makeTargetModel("front", image, {ct.x_px, ct.y_px, ct.hx_px, ct.hy_px},
                                  clip.params.layout, m))
      out.push_back(m);
  }
  for (std::int64_t f = 0; f < scene.frameCount() && out.size() < 2; f += 5) {
    const CameraTruth ct = scene.truth(f).cameras[kCamera];
    if (ct.visible_fraction < 0.98 || ct.face_angle_deg < 150) continue;
    scene.render(f, kCamera, image);
    tracking::TargetModel m;
    if (tracking::makeTargetModel("back", image, {ct.x_px, ct.y_px, ct.hx_px, ct.hy_px},
                                  clip.params.layout, m))
      out.push_back(m);
  }
  return out;
}

// Fraction of frames [from, to) in which the tracker reports tracking with E[S] on the head
// (within one head width of the truth), on the scene rendered with `gain` for cam2.
double trackedOnHead(const Clip& clip, const cv::Vec3d& gain,
                     const std::vector<tracking::TargetModel>& models, std::int64_t from,
                     std::int64_t to) {
  RoomConfig room = clip.room;
  room.cameras[kCamera].color_gain = gain;
  const SyntheticScene scene(room, 1);
  auto tracker = tracking::Tracker::create(clip.params, models);
  EXPECT_TRUE(tracker);
  cv::Mat image;
  int on = 0, n = 0;
  for (std::int64_t f = from; f < to; ++f) {
    scene.render(f, kCamera, image);
    const auto r = tracker->update(image, static_cast<double>(f) / scene.fps());
    const CameraTruth ct = scene.truth(f).cameras[kCamera];
    if (ct.visible_fraction < 0.9) continue;
    ++n;
    if (r.status == tracking::TrackStatus::Tracking &&
        std::hypot(r.estimate.x - ct.x_px, r.estimate.y - ct.y_px) < 2 * ct.hx_px)
      ++on;
  }
  return n ? static_cast<double>(on) / n : 0.0;
}

// What the editor's ModelLearner learns for cam2 from its worker's samples over frames
// [0, frames) at the ground-truth head (the consensus's place), the person facing as the
// truth says.
std::vector<v1::TargetModel> learnt(const Clip& clip, const cv::Vec3d& gain,
                                    const std::vector<v1::TargetModel>& enrolled_proto,
                                    const std::vector<tracking::TargetModel>& enrolled_models,
                                    std::int64_t frames, editor::ModelLearner& learner) {
  RoomConfig room = clip.room;
  room.cameras[kCamera].color_gain = gain;
  const SyntheticScene scene(room, 1);
  const CameraModel& cam = scene.cameras()[kCamera];
  auto tracker = tracking::Tracker::create(clip.params, enrolled_models);  // the worker's
  editor::Consensus consensus;
  consensus.valid = true;
  consensus.agreeing = {"cam1", "cam3"};
  cv::Mat image;
  std::vector<v1::TargetModel> out;
  for (std::int64_t f = 0; f < frames; ++f) {
    scene.render(f, kCamera, image);
    tracker->update(image, static_cast<double>(f) / scene.fps());
    const SceneTruth truth = scene.truth(f);
    const CameraTruth& ct = truth.cameras[kCamera];
    v1::TrackReport report;
    report.set_seq(static_cast<std::uint64_t>(f));
    editor::ModelLearner::Moment m;
    m.camera = "cam2";
    m.report = &report;
    m.image = image.size();
    m.centre_m = cam.centre();
    m.head = editor::HeadInImage{ct.x_px, ct.y_px, ct.hx_px, ct.hy_px};
    m.head_m = truth.head_centre_m;
    // Another camera sees the face when cam2 does, the back when cam2 sees the back.
    m.agreeing.push_back({cam.centre(), ct.face_angle_deg < 90 ? "front" : "back", 0.9});
    m.now_us = static_cast<std::int64_t>(1e6 * static_cast<double>(f) / scene.fps());
    auto sample = learner.propose(m, consensus);
    if (!sample) continue;
    // The worker answers from this frame (the sample's own).
    const v1::ModelSampleResult r =
        worker::takeModelSample(*sample, image, static_cast<std::uint64_t>(f), *tracker);
    std::string log;
    if (auto model = learner.onResult("cam2", r, m.now_us, log)) out = learner.learnt("cam2");
  }
  return editor::mergeModels(enrolled_proto, out);
}

}  // namespace

TEST(ModelLearning, ACameraWithOtherColoursTracksWithTheModelItLearnt) {
  Clip clip;
  ASSERT_GT(clip.params.motion_evidence_width_px, 0) << "the example room has the motion cue on";
  const auto models = enrolled(clip);
  ASSERT_EQ(models.size(), 2u);
  std::vector<v1::TargetModel> proto;
  for (const auto& m : models) proto.push_back(tracking::toProto(m));
  const cv::Vec3d gain{0.55, 1.0, 1.6};  // B, G, R: a much warmer white balance
  const std::int64_t learn_frames = 420, from = 420, to = 600;

  // The enrolled colours hold in the room's own rendering, and not with the other balance.
  const double own = trackedOnHead(clip, clip.room.cameras[kCamera].color_gain, models, from, to);
  const double before = trackedOnHead(clip, gain, models, from, to);
  EXPECT_GT(own, 0.8);
  EXPECT_LT(before, 0.3);

  LearningSection lp = clip.room.learning;
  lp.min_frames = 15;
  lp.min_span_s = 2.0;
  editor::ModelLearner learner(lp, proto);
  const auto set = learnt(clip, gain, proto, models, learn_frames, learner);
  ASSERT_FALSE(learner.learnt("cam2").empty()) << learner.stateJson("cam2").dump();
  std::vector<tracking::TargetModel> with;
  for (const auto& m : set) {
    tracking::TargetModel t;
    ASSERT_TRUE(tracking::fromProto(m, t));
    with.push_back(t);
  }
  const double after = trackedOnHead(clip, gain, with, from, to);
  EXPECT_GT(after, 0.8) << learner.stateJson("cam2").dump();
  RecordProperty("tracked_before", std::to_string(before));
  RecordProperty("tracked_after", std::to_string(after));
  std::printf(
      "cam2 with gain (0.55, 1, 1.6): on the head %.2f with the enrolled models, %.2f "
      "with the learnt ones (%.2f in its own colours); learning: %s\n",
      before, after, own, learner.stateJson("cam2").dump().c_str());
}

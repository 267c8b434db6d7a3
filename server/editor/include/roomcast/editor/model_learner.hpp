#pragma once
// ModelLearner: per-camera target models learnt from the frames where the editor's consensus
// places the head. Enrolled once (in one camera), the person looks different in every other
// camera (white balance, exposure, the view); each camera learns its own front, side and back
// models from its own pixels, so the enrolled colours no longer have to match it.
//
// For every report of a camera the learner decides whether to ask its worker for a sample
// (propose(): a ModelSample for the frame of that report), under guards, each refusal counted
// by reason:
//  - the consensus is valid and placed by two agreeing cameras or by cameras continuing the
//    3-D track ("no consensus", "one camera"); the camera itself is not `unconfirmed` (its
//    tracker holds something else: "unconfirmed");
//  - the head's ellipse (the camera's own estimate when confirmed, else the consensus's head
//    projected) lies wholly inside the image ("outside the image");
//  - no other head (Consensus::other_heads_m, the other person) projects within
//    occluder_head_widths head widths of it ("occluder");
//  - the view is known: the 3-D track faces where it walks (faster than walking_speed_m_s),
//    else the way the agreeing camera with the best front rho sees it (its best view front
//    or back); the angle between that facing and the direction to the camera gives front
//    (< 50 deg), side (50-130) or back ("facing unknown");
//  - at most sample_hz per camera; a view already learnt is not sampled again.
// The worker answers with the ellipse's histogram and its motion evidence (onResult()):
// samples without person evidence (below min_evidence, or the cue unavailable) are refused.
// A view is learnt once min_frames samples spread over min_span_s were taken: its model is
// their average, returned for the owner to put in the camera's model set (mergeModels), the
// worker's next WorkerConfig and the model file.
//
// Pure computation on the values it is given (no clock, no socket). Lifecycle: construct with
// the room's learning section and the enrolled models; setLearnt() for models loaded at start;
// reset() forgets a camera's learning (re-enrolment). Not thread-safe: one owner (the core's
// network thread under its mutex).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/epipolar_coordinator.hpp"

namespace roomcast::editor {

// A camera's model set once it learnt `learnt` (non-empty): the learnt views, and of `base`
// (the enrolled models) only the front while the front is not learnt (the director scores
// the front view), in the order front, side, back, then the others. The other enrolled views
// stay out: in a camera whose colours differ they match other things better than the person
// (the synthetic cam2 with a warm white balance: the enrolled back model held the shirt).
// `learnt` empty: `base` unchanged.
std::vector<roomcast::v1::TargetModel> mergeModels(
    std::vector<roomcast::v1::TargetModel> base,
    const std::vector<roomcast::v1::TargetModel>& learnt);

class ModelLearner {
 public:
  // How an agreeing camera sees the person: its centre and its tracker's best view.
  struct ViewCue {
    cv::Vec3d centre_m;
    std::string best_view;
    double front_rho = 0;
  };
  // What propose() needs of the camera's moment.
  struct Moment {
    std::string camera;
    const roomcast::v1::TrackReport* report = nullptr;  // the camera's newest
    cv::Size image;                                     // its frame size
    cv::Vec3d centre_m;                                 // its centre (calibration)
    Agreement agreement = Agreement::Unknown;
    std::optional<HeadInImage> head;          // the consensus's head in this camera
    std::vector<cv::Point2d> other_heads_px;  // other heads projected into it
    cv::Vec3d head_m{0, 0, 0};                // the consensus's head
    cv::Vec3d velocity_m_s{0, 0, 0};          // the 3-D track's
    std::vector<ViewCue> agreeing;            // the agreeing cameras but this one
    std::int64_t now_us = 0;                  // editor time
  };

  ModelLearner(LearningSection params, std::vector<roomcast::v1::TargetModel> enrolled);

  // A ModelSample to send to the camera's worker, or nullopt (the reason counted).
  std::optional<roomcast::v1::ModelSample> propose(const Moment& m, const Consensus& consensus);
  // The worker's answer. Returns the learnt model when its view was learnt with it; `log`
  // then says so for the log line.
  std::optional<roomcast::v1::TargetModel> onResult(const std::string& camera,
                                                    const roomcast::v1::ModelSampleResult& result,
                                                    std::int64_t now_us, std::string& log);

  // Models of `camera` learnt before (loaded at start from the camera's learnt-model file):
  // their views are not learnt again.
  void setLearnt(const std::string& camera, const std::vector<roomcast::v1::TargetModel>& models);
  // Forgets everything learnt (re-enrolment: new enrolled models).
  void reset(std::vector<roomcast::v1::TargetModel> enrolled);
  // The learnt models of `camera` (front, side, back order).
  std::vector<roomcast::v1::TargetModel> learnt(const std::string& camera) const;
  // /api/state: cameras[].learning.
  nlohmann::json stateJson(const std::string& camera) const;
  std::uint64_t samplesAsked() const { return asked_; }
  std::uint64_t refused(const std::string& reason) const;
  const LearningSection& params() const { return params_; }

 private:
  struct View {
    int frames = 0;
    std::int64_t first_us = 0, last_us = 0;
    std::vector<double> sum;  // histogram sum
    double hx = 0, hy = 0;    // sums of the half axes
    bool learnt = false;
    int learnt_frames = 0;  // 0 with a model loaded at start
  };
  struct Camera {
    std::map<std::string, View> views;
    std::map<std::string, std::uint64_t> refused;
    std::map<std::uint64_t, std::string> pending;  // sample id -> view
    std::int64_t next_us = 0;
    std::uint64_t asked = 0, answered = 0;
    std::map<std::string, roomcast::v1::TargetModel> learnt;  // view -> model
  };
  std::optional<roomcast::v1::ModelSample> refuse(Camera& c, const char* reason);
  std::string viewFor(const Moment& m) const;
  const roomcast::v1::TargetModel* enrolled(const std::string& view) const;

  LearningSection params_;
  std::vector<roomcast::v1::TargetModel> enrolled_;
  std::map<std::string, Camera> cameras_;
  std::uint64_t next_id_ = 1, asked_ = 0;
};

}  // namespace roomcast::editor

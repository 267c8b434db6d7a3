#pragma once
// Where the editor's target models come from. A room file names its model file under
// tracker.models (written by roomcast-enroll); its models go to every worker. A synthetic
// room (every camera placed by `pose:`, none calibrated from a file) without a model file is
// enrolled automatically from the synthetic classroom's ground truth, the way
// roomcast-enroll --groundtruth would: for every camera, front, side and back views averaged
// over several frames where that camera sees the head fully. Per camera, because cameras
// differ in colour response (the synthetic classroom's color_gain; real cameras' white
// balance): a front model enrolled in one camera matches the face seen by another camera
// worse than the back of the head seen by the first can (docs/notes/headers.md), so the
// seed's "highest rho against the front model" would pick the camera with the most similar
// colours, not the most frontal one. A view a camera never shows is taken from the
// all-camera enrolment. So `roomcast-editor --config config/classroom.yaml` (and the demo)
// track without a separate enrolment step.
// Throws std::runtime_error naming the model file when it cannot be read.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/common/room_config.hpp"

namespace roomcast::editor_app {

struct ModelsLoaded {
  std::vector<roomcast::v1::TargetModel> models;  // every worker's, unless per_camera has it
  // Camera id -> that camera's own models (synthetic enrolment); empty for a model file.
  std::map<std::string, std::vector<roomcast::v1::TargetModel>> per_camera;
  std::string origin;  // the file, "synthetic ground truth (seed S)", or "none"
  std::string file;    // the model file ("" without one)
  // Camera id -> the views that camera learnt (editor ModelLearner), from its learnt-model
  // file beside the model file (learntModelPath) when it exists.
  std::map<std::string, std::vector<roomcast::v1::TargetModel>> learnt;
};

// Where the models `camera` learnt are kept: beside the model file, its name with
// ".<camera>.learnt" before the extension (models/person.yml -> models/person.cam2.learnt.yml);
// "" without a model file.
std::string learntModelPath(const std::string& models_file, const std::string& camera);

// True when every camera is a synthetic one (a pose, no calibration file).
bool isSyntheticRoom(const RoomConfig& room);

// `override_file` (the --models option) wins over tracker.models.
ModelsLoaded loadTargetModels(const RoomConfig& room, const std::string& override_file = "",
                              std::uint64_t enrol_seed = 1);

// Enrolment from the synthetic scene's ground truth (front/side/back, each averaged over up
// to `per_view` frames). Empty when the scene never shows a view. `camera_index` >= 0
// enrols from that camera's frames only, -1 from every camera's.
std::vector<roomcast::v1::TargetModel> enrolFromSyntheticScene(const RoomConfig& room,
                                                               std::uint64_t seed, int per_view = 6,
                                                               int camera_index = -1);

}  // namespace roomcast::editor_app

#pragma once
// WorkerIngest: what the workers send. A WorkerHello (admitted by the PeerAuthenticator) is
// checked against the room and the CameraRegistry and answered with the WorkerConfig: this
// camera's calibration, the room's tracker parameters, the target models (the camera's own
// when it has some), thumbnail and JPEG settings. TrackReports, Frames (thumbnail, full, head
// crop) and CameraStatus are validated into the registry (bad values are rejected and counted,
// the worker stays) and passed on: reports and full frames to the Direction, full frames and
// thumbnails to their viewers (EditorOutputs), head crops to the head pose (Direction). After
// each report the ModelLearner may ask the camera's worker for a ModelSample where the
// consensus places the head; the answers (ModelSampleResult) feed it, and a view it learnt
// joins the camera's models: a new WorkerConfig to its worker, EditorOutputs::learnt_models.
//
// Lifecycle: constructed by the EditorCore; setCameraTargetModels() before workers connect.
// Not thread-safe: the core calls it under its mutex on the network thread.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/direction.hpp"
#include "roomcast/editor/editor_outputs.hpp"
#include "roomcast/editor/editor_time.hpp"
#include "roomcast/editor/model_learner.hpp"
#include "roomcast/editor/peer_table.hpp"

namespace roomcast::editor {

class WorkerIngest {
 public:
  // Everything but `models` is borrowed for the ingest's lifetime. Throws naming a
  // calibration file that cannot be read.
  WorkerIngest(const RoomConfig& room, std::vector<roomcast::v1::TargetModel> models,
               CameraRegistry& registry, PeerTable& peers, Direction& direction,
               const EditorOutputs& outputs);

  // See EditorCore::setCameraTargetModels.
  void setCameraTargetModels(
      std::map<std::string, std::vector<roomcast::v1::TargetModel>> per_camera);

  void onHello(PeerId id, Peer& peer, const roomcast::v1::WorkerHello& hello, EditorTime now);
  void onReport(Peer& peer, const roomcast::v1::TrackReport& report, EditorTime now);
  void onFrame(Peer& peer, const roomcast::v1::Frame& frame, EditorTime now);
  void onStatus(Peer& peer, const roomcast::v1::CameraStatus& status);
  void onModelSampleResult(Peer& peer, const roomcast::v1::ModelSampleResult& result,
                           EditorTime now);
  // Models learnt before (camera -> its learnt views, from the learnt-model files): they
  // join the camera's models and are not learnt again. Before workers connect.
  void setLearntModels(const std::map<std::string, std::vector<roomcast::v1::TargetModel>>& learnt);
  const ModelLearner& learner() const { return learner_; }

  // Click-to-enrol (POST /api/enrol): the person whose head is at (fx, fy), fractions of the
  // camera's image, is today's lecturer. The camera's worker is sent a ModelSample there (its
  // full frame); its answer replaces the room's models by that front model, forgets what
  // every camera learnt, sends every worker its new WorkerConfig and calls
  // EditorOutputs::enrolled. Returns "" when the request went out, else why not with `code`
  // 404 (unknown camera), 409 (offline, no frame size yet) or 400 (outside the image).
  std::string enrolAt(const std::string& camera, double fx, double fy, const std::string& who,
                      EditorTime now, int& code);
  // /api/state "enrolment": the pending or last click-to-enrol and its outcome.
  nlohmann::json enrolmentJson() const;
  // The worker left: its camera is offline until it reconnects.
  void onClose(const Peer& peer, const std::string& reason, EditorTime now);

  // What a worker of `camera_id` is told when its hello is served: the room's calibration, or
  // the one fitted to the frame size of the camera's current worker (see onHello).
  roomcast::v1::WorkerConfig workerConfig(const std::string& camera_id) const;
  const std::vector<roomcast::v1::TargetModel>& models() const { return models_; }

 private:
  const RoomConfig& room_;
  std::vector<roomcast::v1::TargetModel> models_;
  std::map<std::string, std::vector<roomcast::v1::TargetModel>> camera_target_models_;
  // Fits the room's calibration of the hello's camera to the frame size it announces
  // (common's fitCalibrationToFrame: a centred crop within 2 % per axis, refused beyond):
  // what its WorkerConfig carries and what the epipolar geometry uses.
  void fitCalibration(const Peer& peer, const roomcast::v1::WorkerHello& hello);
  // After a report: a ModelSample for its camera when the learner's guards hold.
  void learnFrom(Peer& peer, const roomcast::v1::TrackReport& report, EditorTime now);
  // The camera's models: its own, else the room's.
  const std::vector<roomcast::v1::TargetModel>& modelsOf(const std::string& camera) const;

  std::map<std::string, CameraModel> calibration_;       // the room's, per camera
  std::map<std::string, std::string> calibration_yaml_;  // what the camera's worker is sent
  CameraRegistry& registry_;
  PeerTable& peers_;
  Direction& direction_;
  const EditorOutputs& outputs_;
  bool warned_no_models_ = false;
  ModelLearner learner_;
  // The newest click-to-enrol: its ModelSample id (0: none pending) and how it went.
  void finishEnrolment(Peer& peer, const roomcast::v1::ModelSampleResult& result);
  struct Enrolment {
    std::uint64_t id = 0;  // pending sample, 0 when none
    std::string camera, who, outcome;
    double x_px = 0, y_px = 0;
    bool ok = false;
  } enrolment_;
  std::uint64_t next_enrol_id_ = 1ull << 62;  // apart from the learner's ids
};

}  // namespace roomcast::editor

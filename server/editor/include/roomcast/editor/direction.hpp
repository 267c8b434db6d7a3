#pragma once
// Direction: what goes on air and what each worker is asked for. After every change of what
// the cameras report it lets the Director decide the on-air camera (a cut is logged, kept and
// given to EditorOutputs::cut), lets the EpipolarCoordinator send ReinitHints to the cameras
// that lost the person from the tracking ones of the same moment, and sends StreamControl:
// full frames from the on-air camera, from the camera still feeding the programme until the
// new one's first full frame arrives (make before break), and from cameras a viewer watches,
// from nobody else. The on-air camera's full frames become the Programme. With
// headpose.enabled it also runs the HeadPoseService: it picks the pair of cameras asked for
// head crops, hands it their crops, and gives the director the face angles of a current
// pose. It is the one owner of the on-air camera and of the programme camera (whose full
// frames feed the programme).
//
// The operator may overrule the director (applyOperator: POST /api/operator, the dashboard's
// buttons): pin a camera, show the wide camera, or return to automatic. The director keeps
// deciding underneath (its hysteresis and its cuts continue: automaticChoice()), and on
// return its current choice goes on air by the same make-before-break handover as any cut.
// Operator cuts carry the reason "operator". A pinned camera that goes offline gives way to
// the wide camera (the mode becomes "wide", still manual, with a note saying why); a wide
// camera that goes offline in "wide" mode gives the programme back to the director. The
// mode lives in memory only: the editor starts in automatic.
//
// Lifecycle: constructed by the EditorCore (starts the head-pose thread when enabled; the
// destructor stops it). Not thread-safe: the core calls it under its mutex on the network
// thread (the head-pose service has its own thread and lock).

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>
#include <opencv2/core.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/director.hpp"
#include "roomcast/editor/editor_counters.hpp"
#include "roomcast/editor/editor_outputs.hpp"
#include "roomcast/editor/editor_time.hpp"
#include "roomcast/editor/epipolar_coordinator.hpp"
#include "roomcast/editor/head_pose_service.hpp"
#include "roomcast/editor/operator_command.hpp"
#include "roomcast/editor/peer_table.hpp"
#include "roomcast/editor/programme.hpp"

namespace roomcast::editor {

// What became of an operator's command.
struct OperatorOutcome {
  enum class Error {
    None,
    UnknownCamera,  // no camera of that id in the room
    Unavailable,    // the camera asked for (pinned, or the wide one) is offline
  };
  Error error = Error::None;
  std::string message;  // why refused, or what was done
  bool cut = false;     // the programme changed camera
};

class Direction {
 public:
  // Everything is borrowed for the direction's lifetime; `registry` is written only to count
  // the hints sent to a camera. Throws naming a calibration file that cannot be read.
  Direction(const RoomConfig& room, CameraRegistry& registry, PeerTable& peers,
            const EditorOutputs& outputs, EditorCounters& counters);
  ~Direction();
  Direction(const Direction&) = delete;
  Direction& operator=(const Direction&) = delete;

  // The cameras' state may have changed at `now` (the tick: a silent camera goes offline):
  // the director decides.
  void direct(EditorTime now);
  // A report was accepted: the director decides, then hints for the cameras of its moment.
  void onReport(const roomcast::v1::TrackReport& report, EditorTime now);
  // A worker's hello was served / a worker left (its camera is offline in the registry).
  void onWorkerJoined(EditorTime now);
  void onWorkerLeft(const std::string& camera, EditorTime now);
  // `camera`'s full frame `seq` was accepted (the registry's latest): the programme's.
  void onFullFrame(const std::string& camera, std::uint64_t seq, EditorTime now);
  // A head crop the registry accepted: to the head-pose service (dropped when it is off).
  void onHeadCrop(const std::string& camera, const roomcast::v1::Frame& frame);
  // The calibration the geometry uses for `camera`: the room's, moved to the frame size its
  // worker announced (WorkerIngest applies fitCalibrationToFrame), or none (null: the
  // calibration does not fit, the camera takes no part in the epipolar geometry).
  void setCalibration(const std::string& camera, const CameraModel* model);
  // Sends StreamControl to every worker whose wants changed (also when viewers changed).
  void updateStreamControl();

  // The operator's command from `who` (peer address and how it authenticated) at `now`.
  OperatorOutcome applyOperator(const OperatorCommand& command, const std::string& who,
                                EditorTime now);

  // On air: the director's choice in automatic, else the operator's camera.
  const std::string& onAir() const { return on_air_; }
  // When the current shot of the programme began (editor time; 0 before the first).
  std::int64_t shotStartUs() const { return shot_start_us_; }
  // The cuts of the programme, the director's (in automatic) and the operator's; the
  // director's own list (director().cuts()) also has those it made under a manual mode.
  const std::vector<Cut>& cuts() const { return cuts_; }
  OperatorMode operatorMode() const { return mode_; }
  const std::string& pinnedCamera() const { return pinned_; }
  // What the director would put on air now (on air too in automatic).
  const std::string& automaticChoice() const { return director_.onAir(); }
  // The last operator change: who, when (editor time, 0 for none), and a note when the
  // editor changed the mode by itself (a pinned camera went offline).
  const std::string& operatorBy() const { return operator_by_; }
  std::int64_t operatorSinceUs() const { return operator_since_us_; }
  const std::string& operatorNote() const { return operator_note_; }
  const std::string& programmeCamera() const { return programme_camera_; }
  const Director& director() const { return director_; }
  // The epipolar coordinator: its consensus (3-D head, each camera's agreement).
  const EpipolarCoordinator& coordinator() const { return coordinator_; }
  // The director's timeline: the newest `now` it was given (editor time).
  std::int64_t directorClockUs() const { return director_clock_us_; }
  const Programme& programme() const { return programme_; }
  // See EditorCore::stopProgramme.
  void stopProgramme() { programme_.stop(); }
  // Head pose (null when headpose.enabled is off), its camera pair, and whether its newest
  // pose is current (reliable, recent, of this pair) and so steers the director.
  const HeadPoseService* headPose() const { return head_pose_.get(); }
  const std::array<std::string, 2>& headPair() const { return head_pair_; }
  bool headPoseCurrent() const { return head_pose_current_; }

 private:
  void coordinate(std::int64_t ref_us);
  // `cut` goes on air: the programme's cut list, make before break, EditorOutputs::cut,
  // StreamControl. Logged unless `quiet` (the operator's line says it).
  void commitCut(Cut cut, EditorTime now, bool quiet = false);
  Cut cutTo(const std::string& to, std::string reason, std::string detail = {}) const;
  bool online(const std::string& camera, std::int64_t now_us) const;
  // A manual mode whose camera went offline falls back (see the class comment).
  void holdOperatorShot(EditorTime now);
  // The tracker's head box in `camera`'s frame `seq`, while it tracked in that frame.
  std::optional<cv::Rect2d> headFor(const std::string& camera, std::uint64_t seq) const;
  void chooseHeadPosePair();
  void applyHeadPose(std::int64_t now_us);

  const RoomConfig& room_;
  CameraRegistry& registry_;
  PeerTable& peers_;
  const EditorOutputs& outputs_;
  EditorCounters& counters_;
  Director director_;
  EpipolarCoordinator coordinator_;
  std::map<std::string, Agreement> agreement_logged_;  // the last agreement logged per camera
  Programme programme_;
  std::int64_t director_clock_us_ = 0;
  std::string programme_camera_;  // whose full frames feed the programme (make before break)
  std::string on_air_;            // the programme's shot: the director's or the operator's
  std::int64_t shot_start_us_ = 0;
  std::vector<Cut> cuts_;  // the programme's
  OperatorMode mode_ = OperatorMode::Automatic;
  std::string pinned_;  // with OperatorMode::Pinned
  std::string operator_by_, operator_note_;
  std::int64_t operator_since_us_ = 0;
  // headpose.enabled: the service and the two cameras asked for head crops.
  std::unique_ptr<HeadPoseService> head_pose_;
  std::array<std::string, 2> head_pair_;
  bool head_pose_current_ = false;  // logged on change
  std::uint64_t head_pose_rejected_logged_ = 0;
};

}  // namespace roomcast::editor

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
// pose. It is the one owner of the on-air camera (the Director's) and of the programme
// camera (whose full frames feed the programme).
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
#include "roomcast/editor/peer_table.hpp"
#include "roomcast/editor/programme.hpp"

namespace roomcast::editor {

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
  // Sends StreamControl to every worker whose wants changed (also when viewers changed).
  void updateStreamControl();

  const std::string& onAir() const { return director_.onAir(); }
  const std::string& programmeCamera() const { return programme_camera_; }
  const Director& director() const { return director_; }
  // The epipolar coordinator: its consensus (3-D head, each camera's agreement).
  const EpipolarCoordinator& coordinator() const { return coordinator_; }
  // The director's timeline: the newest `now` it was given (editor time).
  std::int64_t directorClockUs() const { return director_clock_us_; }
  const Programme& programme() const { return programme_; }
  // Head pose (null when headpose.enabled is off), its camera pair, and whether its newest
  // pose is current (reliable, recent, of this pair) and so steers the director.
  const HeadPoseService* headPose() const { return head_pose_.get(); }
  const std::array<std::string, 2>& headPair() const { return head_pair_; }
  bool headPoseCurrent() const { return head_pose_current_; }

 private:
  void coordinate(std::int64_t ref_us);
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
  // headpose.enabled: the service and the two cameras asked for head crops.
  std::unique_ptr<HeadPoseService> head_pose_;
  std::array<std::string, 2> head_pair_;
  bool head_pose_current_ = false;  // logged on change
  std::uint64_t head_pose_rejected_logged_ = 0;
};

}  // namespace roomcast::editor

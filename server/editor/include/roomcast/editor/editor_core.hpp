#pragma once
// EditorCore: the editor's protocol logic and state, without sockets (the Asio layer in
// server.hpp / session.hpp only moves envelopes). Per peer it runs the session order of
// proto/roomcast.proto: a worker's WorkerHello is answered with its WorkerConfig (this
// camera's calibration, the room's tracker parameters, the target models) and a
// StreamControl; its TrackReports, Frames and CameraStatus go to the CameraRegistry; a
// handheld's HandheldHello registers it with the MouseService (HandheldStatus back) and its
// MotionVectors move the pointer. ClockPing is answered with ClockPong at once. A message
// in the wrong place or direction is answered with Error{UNEXPECTED} and closes that peer;
// bad values are rejected and counted without closing.
//
// After every accepted report the Director decides what is on air (cuts are logged with
// their reason), the EpipolarCoordinator sends ReinitHints to lost cameras from the
// tracking ones of the same moment, and StreamControl asks full frames of the on-air
// camera and of cameras a viewer watches, and of nobody else. Full frames of the on-air
// camera become the programme (Programme). Outputs go through the callbacks in Outputs.
//
// Threads: every method takes the core's mutex, so the network thread drives it and HTTP
// threads may call stateJson()/metrics() at the same time. Outputs and PeerLink callbacks
// are called with the mutex held: they must be quick and must not call back into the core
// (FrameHub::publish and FramedConnection::send are). Times are editor-time microseconds.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/director.hpp"
#include "roomcast/editor/epipolar_coordinator.hpp"
#include "roomcast/editor/flood_limit.hpp"
#include "roomcast/editor/head_pose_service.hpp"
#include "roomcast/editor/paired_devices.hpp"
#include "roomcast/editor/programme.hpp"

#include "roomcast/input/mouse_service.hpp"

namespace roomcast::editor {

using PeerId = std::uint64_t;

// How the core talks to one connection.
struct PeerLink {
  std::function<bool(const roomcast::v1::Envelope&, bool droppable)> send;
  std::function<void(const std::string& reason)> close;
  std::function<std::uint64_t()> bytes_in;  // wire bytes received so far (may be empty)
};

struct EditorOutputs {
  // A programme frame left the editor (JPEG shared, never modified).
  std::function<void(const ProgrammeFrame&)> programme;
  // A camera's full frame / thumbnail, for its viewers and the dashboard.
  std::function<void(const std::string& camera, const JpegFrame&)> camera_full;
  std::function<void(const std::string& camera, const JpegFrame&)> camera_thumbnail;
  // Viewers of a camera's full-resolution stream (0 when empty).
  std::function<int(const std::string& camera)> viewers;
  // A cut was made (also logged and kept in the cut list).
  std::function<void(const Cut&)> cut;
  // A report was accepted (its camera_id filled in). For evaluation tools.
  std::function<void(const roomcast::v1::TrackReport&)> report;
};

// What peers must prove (proto/roomcast.proto, "Authentication"). Without a room secret,
// workers send their hello directly (the EditorApp allows that on loopback only); handhelds
// always authenticate with the token they got by pairing, so without `devices` they are
// refused.
struct EditorAuth {
  std::string room_secret;           // HMAC key of the workers; empty = not checked
  PairedDevices* devices = nullptr;  // borrowed; the paired handhelds
};

struct EditorCounters {
  std::uint64_t peers_accepted = 0;
  std::uint64_t protocol_errors = 0;  // peers closed for a message out of place
  std::uint64_t rejected_values = 0;  // messages with bad values (not closed)
  std::uint64_t clock_pongs = 0;
  std::uint64_t hints_sent = 0;
  std::uint64_t stream_controls = 0;
  std::uint64_t handshake_timeouts = 0;
  std::uint64_t motion_vectors = 0;
  std::uint64_t ingress_bytes = 0;     // all peers, since start
  std::uint64_t auth_ok = 0;           // peers that proved their key
  std::uint64_t auth_failures = 0;     // wrong proof, unknown device or camera, no key here
  std::uint64_t unauthenticated = 0;   // closed for a hello without authentication
  std::uint64_t pairings = 0;          // handhelds paired
  std::uint64_t pairing_failures = 0;  // wrong or expired codes, pairing paused
  std::uint64_t flood_closed = 0;      // peers closed for exceeding editor.max_*_per_s
};

class EditorCore {
 public:
  // `models`: the target models every worker gets (may be empty: workers then cannot track
  // and the editor says so once). `mouse` may be null (no pointer; handhelds are refused).
  EditorCore(const RoomConfig& room, std::vector<roomcast::v1::TargetModel> models,
             EditorOutputs outputs, input::MouseService* mouse = nullptr, EditorAuth auth = {});
  ~EditorCore();
  EditorCore(const EditorCore&) = delete;
  EditorCore& operator=(const EditorCore&) = delete;

  void onConnect(PeerId peer, PeerLink link, const std::string& address, std::int64_t now_us);
  void onMessage(PeerId peer, const roomcast::v1::Envelope& envelope, std::int64_t now_us);
  void onClose(PeerId peer, const std::string& reason, std::int64_t now_us);
  // Periodic (every ~50 ms): handshake timeouts, stale cameras (director), the mouse
  // watchdog, the rho history, ingress rate.
  void tick(std::int64_t now_us);
  // Viewer counts changed: re-evaluate StreamControl.
  void viewersChanged(std::int64_t now_us);

  // The /api/state document (see server/editor/README.md).
  nlohmann::json stateJson(std::int64_t now_us) const;

  // Read-only views for the HTTP metrics, the eval and tests.
  std::string onAir() const;
  std::vector<Cut> cuts() const;
  EditorCounters counters() const;
  double latencyMsPercentile(double p) const;
  std::uint64_t programmeFrames() const;
  double ingressBytesPerS() const;  // over the last few seconds
  struct CameraMetrics {
    std::string id;
    CameraState state = CameraState::Offline;
    CameraCounters counters;
    double fps = 0;
    bool full_frames = false;
    double rho_front = 0;
    roomcast::v1::TrackStatus status = roomcast::v1::TRACK_STATUS_UNSPECIFIED;
  };
  std::vector<CameraMetrics> cameraMetrics(std::int64_t now_us) const;
  const RoomConfig& room() const { return room_; }
  std::size_t modelCount() const { return models_.size(); }
  // Per-camera target models (camera id -> models) that replace the shared ones in that
  // camera's WorkerConfig, e.g. enrolled in that camera (colour responses differ). Call
  // before workers connect.
  void setCameraTargetModels(
      std::map<std::string, std::vector<roomcast::v1::TargetModel>> per_camera);
  // The current pairing code ("" while paused or without a device store); makes one when
  // none is valid at `now_us`.
  std::string pairingCode(std::int64_t now_us);
  // Removes a paired handheld (and closes its session). False when it was not paired.
  bool revokeHandheld(const std::string& id, std::int64_t now_us);

 private:
  enum class Role { Unknown, Worker, Handheld };
  enum class Auth { None, Challenged, Done };
  struct Peer {
    Auth auth = Auth::None;
    std::string auth_role, auth_identity, auth_key, nonce, counter_nonce;
    PeerLink link;
    std::string address;
    Role role = Role::Unknown;
    std::string camera_id;  // workers
    std::string name;       // handhelds
    std::string mode;       // handhelds: "mouse", "rotation" or "face"
    // Face-mode handhelds: the observations they sent (shown in /api/state).
    std::uint64_t faces = 0;
    std::optional<roomcast::v1::FaceObservation> last_face;
    std::int64_t last_face_us = 0;  // when it arrived (now_us of onMessage)
    std::int64_t connected_us = 0;
    std::optional<bool> full_frames_sent;  // last StreamControl
    std::optional<bool> head_crops_sent;
    FloodLimit flood;  // editor.max_messages_per_s / max_bytes_per_s
    bool closing = false;
  };

  void handleWorkerHello(PeerId id, Peer& peer, const roomcast::v1::WorkerHello& hello,
                         std::int64_t now_us);
  void handleHandheldHello(PeerId id, Peer& peer, const roomcast::v1::HandheldHello& hello,
                           std::int64_t now_us);
  void handleReport(Peer& peer, const roomcast::v1::TrackReport& report, std::int64_t now_us);
  void handleFrame(Peer& peer, const roomcast::v1::Frame& frame, std::int64_t now_us);
  void protocolError(PeerId id, Peer& peer, roomcast::v1::Error::Code code,
                     const std::string& message);
  void authFailure(PeerId id, Peer& peer, const std::string& message, bool unauthenticated = false);
  void handleAuth(PeerId id, Peer& peer, const roomcast::v1::AuthResponse& auth);
  void handlePair(PeerId id, Peer& peer, const roomcast::v1::PairRequest& request,
                  std::int64_t now_us);
  void refreshPairingCode(std::int64_t now_us);
  void closeRevokedHandhelds();
  void floodClose(PeerId id, Peer& peer, const std::string& why);
  void rejectValue(Peer& peer, const std::string& what, const std::string& why);
  void direct(std::int64_t now_us);
  void coordinate(std::int64_t ref_us, std::int64_t now_us);
  void updateStreamControl();
  roomcast::v1::WorkerConfig workerConfig(const std::string& camera_id) const;
  Peer* workerPeer(const std::string& camera_id);
  void flushHandheldStatus();
  std::optional<cv::Rect2d> headFor(const std::string& camera_id, std::uint64_t seq) const;
  void chooseHeadPosePair();
  void applyHeadPose(std::int64_t now_us);
  nlohmann::json headPoseJson(std::int64_t now_us) const;

  RoomConfig room_;
  std::vector<roomcast::v1::TargetModel> models_;
  std::map<std::string, std::vector<roomcast::v1::TargetModel>> camera_target_models_;
  EditorOutputs outputs_;
  input::MouseService* mouse_ = nullptr;
  std::vector<std::pair<PeerId, roomcast::v1::HandheldStatus>> pending_handheld_status_;

  mutable std::mutex mutex_;
  std::map<PeerId, Peer> peers_;
  std::map<std::string, PeerId> worker_of_camera_;
  CameraRegistry registry_;
  Director director_;
  EpipolarCoordinator coordinator_;
  Programme programme_;
  std::map<std::string, CameraModel> camera_models_;
  std::map<std::string, std::string> calibration_yaml_;
  std::int64_t director_clock_us_ = 0;
  std::string programme_camera_;  // whose full frames feed the programme (make before break)
  EditorCounters counters_;
  std::map<std::string, std::deque<std::pair<std::int64_t, float>>> rho_history_;  // per camera
  std::int64_t next_history_us_ = 0;
  std::deque<std::pair<std::int64_t, std::uint64_t>> ingress_samples_;  // (time, total bytes)
  std::map<PeerId, std::uint64_t> peer_bytes_;
  bool warned_no_models_ = false;
  EditorAuth auth_;
  std::string pairing_code_;
  std::int64_t pairing_expires_us_ = 0;
  std::int64_t pairing_locked_until_us_ = 0;
  int pairing_failures_ = 0;
  std::int64_t next_devices_check_us_ = 0;
  // headpose.enabled: the two cameras asked for head crops and the service that runs on them.
  std::unique_ptr<HeadPoseService> head_pose_;
  std::array<std::string, 2> head_pair_;
  bool head_pose_current_ = false;  // logged on change
  std::uint64_t head_pose_rejected_logged_ = 0;
};

}  // namespace roomcast::editor

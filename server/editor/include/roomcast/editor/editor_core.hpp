#pragma once
// EditorCore: the editor's protocol logic and state, without sockets (the Asio layer in
// server.hpp / session.hpp only moves envelopes). Per peer it runs the session order of
// proto/roomcast.proto and hands each message to the component that owns it:
// - PeerAuthenticator: AuthResponse (challenge-response), PairRequest, whether a hello may be
//   served, revoked handhelds;
// - WorkerIngest: a worker's WorkerHello (answered with its WorkerConfig), TrackReports,
//   Frames and CameraStatus, into the CameraRegistry;
// - HandheldHandler: a handheld's HandheldHello (registered with the MouseService), its
//   MotionVectors (the pointer), IMU samples and face observations;
// - Direction: after every accepted report the Director decides what is on air, the
//   EpipolarCoordinator hints lost cameras, StreamControl asks full frames of the on-air
//   camera and of cameras a viewer watches, and the on-air camera's frames become the
//   Programme;
// - StateReporter: the /api/state document and the metrics.
// ClockPing is answered with ClockPong at once. A message in the wrong place or direction is
// answered with Error{UNEXPECTED} and closes that peer; bad values are rejected and counted
// without closing; a peer over its flood budget is closed.
//
// Time comes in: every call gets an EditorTime (editor/wall time for what pairs with capture
// stamps, monotonic time for timeouts and rates; see editor_time.hpp); the core reads no
// clock. Threads: every method takes the core's mutex, so the network thread drives it and
// HTTP threads may call stateJson()/metrics() at the same time; the components are not
// thread-safe and run only under that mutex. Outputs and PeerLink callbacks are called with
// the mutex held: they must be quick and must not call back into the core
// (FrameHub::publish and FramedConnection::send are).

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/direction.hpp"
#include "roomcast/editor/editor_counters.hpp"
#include "roomcast/editor/editor_outputs.hpp"
#include "roomcast/editor/editor_time.hpp"
#include "roomcast/editor/handheld_handler.hpp"
#include "roomcast/editor/peer_authenticator.hpp"
#include "roomcast/editor/peer_table.hpp"
#include "roomcast/editor/state_reporter.hpp"
#include "roomcast/editor/worker_ingest.hpp"

#include "roomcast/input/mouse_service.hpp"

namespace roomcast::editor {

class EditorCore {
 public:
  // `models`: the target models every worker gets (may be empty: workers then cannot track
  // and the editor says so once). `mouse` may be null (no pointer; handhelds are refused).
  EditorCore(const RoomConfig& room, std::vector<roomcast::v1::TargetModel> models,
             EditorOutputs outputs, input::MouseService* mouse = nullptr, EditorAuth auth = {});
  ~EditorCore();
  EditorCore(const EditorCore&) = delete;
  EditorCore& operator=(const EditorCore&) = delete;

  void onConnect(PeerId peer, PeerLink link, const std::string& address, EditorTime now);
  void onMessage(PeerId peer, const roomcast::v1::Envelope& envelope, EditorTime now);
  void onClose(PeerId peer, const std::string& reason, EditorTime now);
  // Periodic (every ~50 ms): handshake timeouts, the devices file, stale
  // cameras (director), the mouse watchdog, the rho history, ingress rate.
  void tick(EditorTime now);
  // Viewer counts changed: re-evaluate StreamControl.
  void viewersChanged(EditorTime now);
  // Stops the programme's reframe thread (output.reframe): EditorOutputs::programme is not
  // called once it returns. The program calls it before its outputs go away; safe twice.
  void stopProgramme();

  // The operator overrules the director (POST /api/operator; body and rules in
  // operator_command.hpp and direction.hpp). `who`: the client's address and how it
  // authenticated, for the log. Every refusal is counted (counters().operator_refused).
  struct OperatorReply {
    enum class Status {
      Ok,
      BadRequest,     // the body: not JSON, unknown mode or key, camera missing
      UnknownCamera,  // no such camera in the room
      Unavailable,    // the camera asked for is offline
    };
    Status status = Status::Ok;
    std::string message;       // what was done, or why not
    nlohmann::json operator_;  // the operator section of /api/state after the command
  };
  OperatorReply operatorRequest(std::string_view body, const std::string& who, EditorTime now);

  // Click-to-enrol (POST /api/enrol, the dashboard's click on a camera image): body
  // {"camera": ID, "x": FX, "y": FY}, the click as fractions of the image (0..1). Status 200
  // (the worker was asked), 400 (not JSON, keys missing or unknown, outside the image), 404
  // (unknown camera), 409 (camera offline); every refusal counted (counters().enrol_refused).
  struct EnrolReply {
    int status = 200;
    std::string message;
  };
  EnrolReply enrolRequest(std::string_view body, const std::string& who, EditorTime now);

  // The /api/state document (see server/editor/README.md).
  nlohmann::json stateJson(EditorTime now) const;

  // Read-only views for the HTTP metrics, the eval and tests.
  std::string onAir() const;
  std::vector<Cut> cuts() const;
  EditorCounters counters() const;
  double latencyMsPercentile(double p) const;
  std::uint64_t programmeFrames() const;
  double ingressBytesPerS() const;  // over the last few seconds
  using CameraMetrics = editor::CameraMetrics;
  std::vector<CameraMetrics> cameraMetrics(EditorTime now) const;
  const RoomConfig& room() const { return room_; }
  std::size_t modelCount() const { return ingest_.models().size(); }
  // Per-camera target models (camera id -> models) that replace the shared ones in that
  // camera's WorkerConfig, e.g. enrolled in that camera (colour responses differ). Call
  // before workers connect.
  void setCameraTargetModels(
      std::map<std::string, std::vector<roomcast::v1::TargetModel>> per_camera);
  // Models each camera learnt before (its learnt-model file; ModelLearner): they join its
  // models and are not learnt again. Call before workers connect, after setCameraTargetModels.
  void setLearntModels(const std::map<std::string, std::vector<roomcast::v1::TargetModel>>& learnt);
  // The open pairing window's code ("" when pairing is closed or without a device store).
  std::string pairingCode(EditorTime now) const;
  // Opens a pairing window of editor.pairing_code_s and returns its code ("" without a device
  // store); `who` opened it ("--pair-window", "SIGUSR1", the dashboard's client), for the log.
  std::string openPairingWindow(EditorTime now, const std::string& who);
  // Removes a paired handheld (and closes its session). False when it was not paired.
  bool revokeHandheld(const std::string& id, EditorTime now);

 private:
  const RoomConfig room_;
  const EditorOutputs outputs_;
  mutable std::mutex mutex_;
  EditorCounters counters_;
  PeerTable peers_;
  CameraRegistry registry_;
  Direction direction_;
  WorkerIngest ingest_;
  HandheldHandler handhelds_;
  PeerAuthenticator auth_;
  StateReporter reporter_;
};

}  // namespace roomcast::editor

#pragma once
// StateReporter: what the editor shows of itself. It builds the /api/state document (see
// server/editor/README.md) and the per-camera metrics from the core's components, and keeps
// the two things the dashboard plots over time: every camera's front rho (4 samples a second
// over the last minute) and the wire bytes received from all peers (the ingress rate over the
// last 5 s).
//
// Lifecycle: constructed by the EditorCore after the components it reads (borrowed for its
// lifetime); tick() samples, onClose() counts a leaving peer's last bytes. Not thread-safe:
// the core calls it under its mutex (the network thread ticks, HTTP threads read the state).

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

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
#include "roomcast/editor/worker_ingest.hpp"

namespace roomcast::editor {

// One camera's figures for the HTTP metrics, the eval and tests.
struct CameraMetrics {
  std::string id;
  CameraState state = CameraState::Offline;
  CameraCounters counters;
  double fps = 0;
  bool full_frames = false;
  double rho_front = 0;
  roomcast::v1::TrackStatus status = roomcast::v1::TRACK_STATUS_UNSPECIFIED;
};

// The components the state is read from (all borrowed).
struct EditorParts {
  const RoomConfig& room;
  const CameraRegistry& registry;
  const PeerTable& peers;
  const Direction& direction;
  const WorkerIngest& ingest;
  const HandheldHandler& handhelds;
  const PeerAuthenticator& auth;
  const EditorOutputs& outputs;
};

class StateReporter {
 public:
  // `counters` is borrowed too: the reporter adds the ingress bytes.
  StateReporter(EditorParts parts, EditorCounters& counters);

  // Every peer's wire bytes since the last tick, the ingress rate's and the rho plot's samples.
  void tick(EditorTime now);
  // A peer left: its bytes since the last tick still count.
  void onClose(PeerId id, const Peer& peer);

  nlohmann::json stateJson(EditorTime now) const;
  // The "operator" section: mode, pinned camera, what the director would choose, who made the
  // last change, the fallback note, the counters.
  nlohmann::json operatorJson() const;
  std::vector<CameraMetrics> cameraMetrics(EditorTime now) const;
  double ingressBytesPerS() const;  // over the last few seconds

 private:
  nlohmann::json cameraJson(const std::string& id, EditorTime now) const;
  nlohmann::json headPoseJson(EditorTime now) const;
  // handhelds, face_handhelds, paired_handhelds, pairing and auth.
  void addPeers(nlohmann::json& state, EditorTime now) const;

  EditorParts parts_;
  EditorCounters& counters_;
  std::map<std::string, std::deque<std::pair<std::int64_t, float>>> rho_history_;  // per camera
  std::int64_t next_history_us_ = 0;
  std::deque<std::pair<std::int64_t, std::uint64_t>> ingress_samples_;  // (time, total bytes)
  std::map<PeerId, std::uint64_t> peer_bytes_;
};

}  // namespace roomcast::editor

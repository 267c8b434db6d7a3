#pragma once
// HandheldHandler: the editor's side of an authenticated handheld. Its HandheldHello registers
// it with the MouseService (HandheldStatus back: it controls the pointer or waits its turn);
// a face-mode handheld reports faces and never holds or queues for the pointer. MotionVectors
// move the pointer; IMU samples and face observations are checked (NaN, infinite or absurd
// values are rejected and counted) and the faces kept for /api/state. Status changes of the
// mouse service (a handover when the controller leaves, the watchdog) go back to the
// handhelds they concern.
//
// Lifecycle: constructed by the EditorCore with its mouse service (may be null: no pointer,
// pointer handhelds are refused); it listens to the service's status until destroyed.
// Not thread-safe: the core calls it under its mutex on the network thread, and the service's
// listener, called from inside those calls, only queues (flushStatus() sends).

#include <cstdint>
#include <utility>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/editor/editor_counters.hpp"
#include "roomcast/editor/editor_time.hpp"
#include "roomcast/editor/peer_table.hpp"
#include "roomcast/input/mouse_service.hpp"

namespace roomcast::editor {

class HandheldHandler {
 public:
  // `mouse` (may be null) and `peers` are borrowed for the handler's lifetime.
  HandheldHandler(input::MouseService* mouse, PeerTable& peers, EditorCounters& counters);
  ~HandheldHandler();
  HandheldHandler(const HandheldHandler&) = delete;
  HandheldHandler& operator=(const HandheldHandler&) = delete;

  // A hello the PeerAuthenticator admitted; bad values or an unknown mode close the peer.
  void onHello(PeerId id, Peer& peer, const roomcast::v1::HandheldHello& hello);
  void onMotion(PeerId id, Peer& peer, const roomcast::v1::MotionVector& motion, EditorTime now);
  void onImu(Peer& peer, const roomcast::v1::ImuSample& sample);
  void onFace(Peer& peer, const roomcast::v1::FaceObservation& face, EditorTime now);
  void onClose(PeerId id, const Peer& peer, const std::string& reason);
  // The pointer's heartbeat watchdog.
  void tick(EditorTime now);
  // Sends the HandheldStatus changes the mouse service reported since the last flush.
  void flushStatus();

  const input::MouseService* mouse() const { return mouse_; }

 private:
  input::MouseService* mouse_;
  PeerTable& peers_;
  EditorCounters& counters_;
  std::vector<std::pair<PeerId, roomcast::v1::HandheldStatus>> pending_status_;
};

}  // namespace roomcast::editor

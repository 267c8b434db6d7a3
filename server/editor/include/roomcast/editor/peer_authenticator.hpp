#pragma once
// PeerAuthenticator: who may talk to the editor (proto/roomcast.proto, "Authentication").
// It runs the challenge-response of AuthResponse/AuthChallenge (workers prove the room secret,
// handhelds the token they got by pairing; the editor proves itself first), decides whether a
// WorkerHello or HandheldHello may be served, pairs handhelds (PairRequest with the code of
// an open PairingCode window: a new device and token in PairedDevices; pairing a known id
// again replaces its token and closes its old session), notices a devices file that another
// process changed and closes the sessions of revoked handhelds. A refusal sends
// Error{ERROR_AUTH} (or the pairing's own codes), is logged and counted, and closes that peer.
//
// Lifecycle: constructed by the EditorCore with the room and EditorAuth (pairing closed);
// tick() checks the devices file once a second. Not thread-safe: the core calls it
// under its mutex on the network thread.

#include <cstdint>
#include <optional>
#include <string>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/editor_counters.hpp"
#include "roomcast/editor/editor_time.hpp"
#include "roomcast/editor/paired_devices.hpp"
#include "roomcast/editor/pairing_code.hpp"
#include "roomcast/editor/peer_table.hpp"

namespace roomcast::editor {

// What peers must prove (proto/roomcast.proto, "Authentication"). Without a room secret,
// workers send their hello directly (the EditorApp allows that on loopback only); handhelds
// always authenticate with the token they got by pairing, so without `devices` they are
// refused.
struct EditorAuth {
  std::string room_secret;           // HMAC key of the workers; empty = not checked
  PairedDevices* devices = nullptr;  // borrowed; the paired handhelds
};

class PeerAuthenticator {
 public:
  // `room` and `peers` are borrowed for the authenticator's lifetime.
  PeerAuthenticator(const RoomConfig& room, EditorAuth auth, PeerTable& peers,
                    EditorCounters& counters);

  // Either step of the challenge-response.
  void onAuthResponse(PeerId id, Peer& peer, const roomcast::v1::AuthResponse& response);
  void onPairRequest(PeerId id, Peer& peer, const roomcast::v1::PairRequest& request,
                     EditorTime now);
  // Whether the hello may be served (the peer proved the identity it claims, or workers need
  // no secret here); false when the peer was refused and closed.
  bool admitWorkerHello(PeerId id, Peer& peer, const roomcast::v1::WorkerHello& hello);
  bool admitHandheldHello(PeerId id, Peer& peer, const roomcast::v1::HandheldHello& hello);
  // The peer left; one that hung up on the editor's proof is counted as a failure.
  void onClose(PeerId id, const Peer& peer, const std::string& reason);
  // Refuses and closes a peer: Error{ERROR_AUTH}; counted as unauthenticated or as a failure.
  void refuse(PeerId id, Peer& peer, const std::string& message, bool unauthenticated = false);
  // The same, logging `detail` but telling the peer only `to_peer` (before authentication the
  // peer learns no camera id, device id or path).
  void refuseWith(PeerId id, Peer& peer, const std::string& detail, const std::string& to_peer,
                  bool unauthenticated = false);

  // The devices file (another process may have revoked a device).
  void tick(EditorTime now);
  // Opens a pairing window (PairingCode::open) and returns its code ("" without a device
  // store); `who` opened it, for the log (the code itself is logged at debug only).
  std::string openPairingWindow(EditorTime now, const std::string& who);
  // The open window's pairing code ("" when pairing is closed or without a device store).
  std::string pairingCode(EditorTime now) const;
  // Removes a paired handheld and closes its session; false when it was not paired (or the
  // file could not be written: logged).
  bool revoke(const std::string& id);

  bool workersNeedSecret() const { return !auth_.room_secret.empty(); }
  const PairedDevices* devices() const { return auth_.devices; }
  // The pairing code's state; null without a device store.
  const PairingCode* pairing() const { return pairing_ ? &*pairing_ : nullptr; }

 private:
  void closeRevokedHandhelds();
  // False (the peer refused with Error{ERROR_PROTOCOL_VERSION} and closed) when `version`
  // is not kProtocolVersion; `role` names the peer in the message.
  bool admitVersion(PeerId id, Peer& peer, std::uint32_t version, const char* role);

  const RoomConfig& room_;
  EditorAuth auth_;
  PeerTable& peers_;
  EditorCounters& counters_;
  std::optional<PairingCode> pairing_;  // with a device store only
  std::int64_t next_devices_check_us_ = 0;
};

}  // namespace roomcast::editor

#pragma once
// PeerTable: the editor's connections as its core sees them, by PeerId: each Peer's link
// (send, close, bytes received), where it connected from and when, its role once its hello
// was served, its flood budget, its authentication, and the state the worker and handheld
// components keep for it; and which worker serves which camera. It also closes a peer the
// one way the protocol wants (Error sent, then the link closed, nothing read from it again)
// and counts and logs the messages it rejects.
//
// Lifecycle: add() on connect, remove() on close (which also forgets the camera a worker
// served). Not thread-safe: it is the EditorCore's, used under the core's mutex on the
// network thread (and read by the state under the same mutex).

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/editor/editor_counters.hpp"
#include "roomcast/editor/flood_limit.hpp"

namespace roomcast::editor {

using PeerId = std::uint64_t;

// How the core talks to one connection.
struct PeerLink {
  std::function<bool(const roomcast::v1::Envelope&, bool droppable)> send;
  std::function<void(const std::string& reason)> close;
  std::function<std::uint64_t()> bytes_in;  // wire bytes received so far (may be empty)
  // Its hello was served (may be empty): the connection leaves the limits of the ones that
  // have not authenticated (the Server's ConnectionLimit and 64 KiB per message).
  std::function<void()> admitted;
  // The TLS session's channel binding (tlsChannelBinding()), which the authentication's
  // proofs cover; "" on plain TCP.
  std::string channel_binding;
};

enum class PeerRole { Unknown, Worker, Handheld };
enum class AuthStage { None, Challenged, Done };

// One connection. The groups below are each written by one component.
struct Peer {
  PeerLink link;
  std::string address;
  std::int64_t connected_mono_us = 0;
  PeerRole role = PeerRole::Unknown;  // set when its hello is served
  FloodLimit flood;                   // editor.max_messages_per_s / max_bytes_per_s
  bool closing = false;               // closed by the editor: nothing more is read

  // PeerAuthenticator: the challenge-response (proto/roomcast.proto, "Authentication").
  AuthStage auth = AuthStage::None;
  std::string auth_role, auth_identity, auth_key, nonce, counter_nonce;

  // Workers: the camera (WorkerIngest) and the last StreamControl sent (Direction).
  std::string camera_id;
  std::optional<bool> full_frames_sent;
  std::optional<bool> head_crops_sent;

  // Handhelds (HandheldHandler): name, mode ("mouse", "rotation" or "face"), and for
  // face-mode handhelds the observations they sent (shown in /api/state).
  std::string name;
  std::string mode;
  std::uint64_t faces = 0;
  std::optional<roomcast::v1::FaceObservation> last_face;
  std::int64_t last_face_mono_us = 0;  // when it arrived
};

class PeerTable {
 public:
  explicit PeerTable(EditorCounters& counters) : counters_(counters) {}

  Peer& add(PeerId id) { return peers_[id]; }
  // The peer, closing or not; null when unknown.
  Peer* find(PeerId id);
  const Peer* find(PeerId id) const;
  // Takes the peer out (a worker's camera is forgotten with it); nullopt when unknown.
  std::optional<Peer> remove(PeerId id);
  std::map<PeerId, Peer>& all() { return peers_; }
  const std::map<PeerId, Peer>& all() const { return peers_; }
  std::size_t size() const { return peers_.size(); }

  // `id`'s hello for `camera` was served.
  void bindWorker(const std::string& camera, PeerId id) { worker_of_camera_[camera] = id; }
  const std::map<std::string, PeerId>& workers() const { return worker_of_camera_; }
  // The worker of `camera` if it is not closing (to send to), else null.
  Peer* openWorker(const std::string& camera);
  // The worker of `camera`, closing or not (for the state), else null.
  const Peer* worker(const std::string& camera) const;

  // Sends Error{code, message}, marks the peer closing and closes its link.
  static void closeWithError(Peer& peer, roomcast::v1::Error::Code code,
                             const std::string& message);
  // A message out of place (or a hello that cannot be served): logged, counted, closed.
  // `message` goes to the peer; the log line has `log_detail` instead when it is not empty
  // (what the peer must not be told: a camera id, the room file's path).
  void protocolError(PeerId id, Peer& peer, roomcast::v1::Error::Code code,
                     const std::string& message, const std::string& log_detail = "");
  // Over its flood budget (`why`, FloodLimit::describe): logged, counted, closed.
  void floodClose(PeerId id, Peer& peer, const std::string& why);
  // A message with bad values: counted and ignored; logged once per hundred.
  void rejectValue(const Peer& peer, const std::string& what, const std::string& why);

 private:
  EditorCounters& counters_;
  std::map<PeerId, Peer> peers_;
  std::map<std::string, PeerId> worker_of_camera_;
};

}  // namespace roomcast::editor

#include "roomcast/editor/peer_table.hpp"

#include <spdlog/spdlog.h>

#include "roomcast/common/log.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;

Peer* PeerTable::find(PeerId id) {
  auto it = peers_.find(id);
  return it == peers_.end() ? nullptr : &it->second;
}

const Peer* PeerTable::find(PeerId id) const {
  auto it = peers_.find(id);
  return it == peers_.end() ? nullptr : &it->second;
}

std::optional<Peer> PeerTable::remove(PeerId id) {
  auto it = peers_.find(id);
  if (it == peers_.end()) return std::nullopt;
  std::optional<Peer> peer(std::move(it->second));
  peers_.erase(it);
  if (peer->role == PeerRole::Worker) worker_of_camera_.erase(peer->camera_id);
  return peer;
}

Peer* PeerTable::openWorker(const std::string& camera) {
  auto it = worker_of_camera_.find(camera);
  if (it == worker_of_camera_.end()) return nullptr;
  Peer* p = find(it->second);
  return !p || p->closing ? nullptr : p;
}

const Peer* PeerTable::worker(const std::string& camera) const {
  auto it = worker_of_camera_.find(camera);
  return it == worker_of_camera_.end() ? nullptr : find(it->second);
}

void PeerTable::closeWithError(Peer& peer, v1::Error::Code code, const std::string& message) {
  v1::Envelope env;
  env.mutable_error()->set_code(code);
  env.mutable_error()->set_message(message);
  if (peer.link.send) peer.link.send(env, false);
  peer.closing = true;
  if (peer.link.close) peer.link.close(message);
}

void PeerTable::protocolError(PeerId id, Peer& peer, v1::Error::Code code,
                              const std::string& message, const std::string& log_detail) {
  ++counters_.protocol_errors;
  spdlog::warn("Closing connection {} from {}{}: {}", id, peer.address,
               peer.camera_id.empty() ? "" : " (" + peer.camera_id + ")",
               printable(log_detail.empty() ? message : log_detail, kLogMessageBytes));
  closeWithError(peer, code, message);
}

void PeerTable::floodClose(PeerId id, Peer& peer, const std::string& why) {
  ++counters_.flood_closed;
  const std::string who =
      peer.camera_id.empty()
          ? (peer.auth_identity.empty() ? "" : " (" + printable(peer.auth_identity) + ")")
          : " (" + peer.camera_id + ")";
  spdlog::warn("Closing connection {} from {}{}: flood, {}; other sessions continue", id,
               peer.address, who, printable(why, kLogMessageBytes));
  closeWithError(peer, v1::Error::ERROR_RATE_LIMIT, "flood: " + why);
}

void PeerTable::rejectValue(const Peer& peer, const std::string& what, const std::string& why) {
  ++counters_.rejected_values;
  // One line for the first rejection, then one per hundred: a broken worker must not
  // flood the log.
  if (counters_.rejected_values % 100 == 1)
    spdlog::warn("Rejected {} from {} ({}): {}; ignored ({} rejected so far)", what,
                 peer.camera_id.empty() ? peer.address : peer.camera_id, peer.address,
                 printable(why, kLogMessageBytes), counters_.rejected_values);
}

}  // namespace roomcast::editor

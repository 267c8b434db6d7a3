#include "roomcast/editor/peer_authenticator.hpp"

#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/protocol.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

// What a peer that failed authentication is told: nothing about which cameras or devices exist
// or where the room file is (the editor's log line has the reason).
constexpr const char* kAuthRefused =
    "authentication refused: unknown identity or wrong key (the editor's log says which)";

// The role a client claims, for a message about it ("client" when it is not one of ours).
const char* claimedRole(const std::string& role) {
  return role == "worker" ? "worker" : role == "handheld" ? "handheld" : "client";
}

}  // namespace

PeerAuthenticator::PeerAuthenticator(const RoomConfig& room, EditorAuth auth, PeerTable& peers,
                                     EditorCounters& counters)
    : room_(room), auth_(std::move(auth)), peers_(peers), counters_(counters) {
  if (auth_.devices) pairing_.emplace(PairingCode::Params::fromConfig(room_.editor));
}

void PeerAuthenticator::refuse(PeerId id, Peer& peer, const std::string& message,
                               bool unauthenticated) {
  refuseWith(id, peer, message, message, unauthenticated);
}

void PeerAuthenticator::refuseWith(PeerId id, Peer& peer, const std::string& detail,
                                   const std::string& to_peer, bool unauthenticated) {
  ++(unauthenticated ? counters_.unauthenticated : counters_.auth_failures);
  spdlog::warn("Refused connection {} from {}{}: {}; closed", id, peer.address,
               peer.auth_identity.empty() ? "" : " (" + printable(peer.auth_identity) + ")",
               printable(detail, kLogMessageBytes));
  PeerTable::closeWithError(peer, v1::Error::ERROR_AUTH, to_peer);
}

bool PeerAuthenticator::admitVersion(PeerId id, Peer& peer, std::uint32_t version,
                                     const char* role) {
  const std::string problem = protocolVersionProblem(version, role, "editor");
  if (problem.empty()) return true;
  peers_.protocolError(id, peer, v1::Error::ERROR_PROTOCOL_VERSION, problem);
  return false;
}

bool PeerAuthenticator::admitWorkerHello(PeerId id, Peer& peer, const v1::WorkerHello& hello) {
  if (!auth_.room_secret.empty() && !(peer.auth == AuthStage::Done && peer.auth_role == "worker")) {
    refuse(id, peer,
           "worker hello without authentication: this editor needs the room "
           "secret (roomcast-worker --secret-file)",
           true);
    return false;
  }
  if (peer.auth == AuthStage::Done && peer.auth_identity != hello.camera_id()) {
    refuse(id, peer,
           fmt::format("authenticated as '{}', hello for camera '{}'", peer.auth_identity,
                       hello.camera_id()));
    return false;
  }
  // Without authentication the hello is the first message, which carries the version (an
  // authenticated worker's was checked with its AuthResponse).
  return peer.auth == AuthStage::Done || admitVersion(id, peer, hello.protocol_version(), "worker");
}

bool PeerAuthenticator::admitHandheldHello(PeerId id, Peer& peer, const v1::HandheldHello& hello) {
  if (!(peer.auth == AuthStage::Done && peer.auth_role == "handheld")) {
    refuse(id, peer,
           "handheld hello without authentication: pair it first "
           "(roomcast-handheld --pair CODE, the code is on the editor's "
           "console and dashboard)",
           true);
    return false;
  }
  if (peer.auth_identity != hello.device_id()) {
    refuse(id, peer,
           fmt::format("authenticated as '{}', hello for device '{}'", peer.auth_identity,
                       hello.device_id()));
    return false;
  }
  return true;  // its protocol version was checked with its AuthResponse
}

void PeerAuthenticator::onAuthResponse(PeerId id, Peer& peer, const v1::AuthResponse& a) {
  if (peer.role != PeerRole::Unknown || peer.auth == AuthStage::Done)
    return peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                                "AuthResponse after authentication");
  if (peer.auth == AuthStage::None) {
    // First message: who the peer claims to be and its nonce; the editor proves itself.
    if (!admitVersion(id, peer, a.protocol_version(), claimedRole(a.role()))) return;
    if (!a.mac().empty()) return refuse(id, peer, "AuthResponse with a proof before the challenge");
    if (a.counter_nonce().size() != kAuthNonceBytes)
      return refuse(id, peer,
                    fmt::format("counter_nonce must be {} bytes, got {}", kAuthNonceBytes,
                                a.counter_nonce().size()));
    if (a.identity().empty() || a.identity().size() > 128)
      return refuse(id, peer, "identity must have 1 to 128 bytes");
    std::string key;
    if (a.role() == "worker") {
      if (auth_.room_secret.empty())
        return refuse(id, peer,
                      "this editor has no room secret (editor.secret_file): give it the "
                      "worker's key, or start the worker without --secret-file");
      if (!room_.camera(a.identity()))
        return refuseWith(
            id, peer,
            fmt::format("camera '{}' is not in the room file {}", a.identity(), room_.file),
            kAuthRefused);
      key = auth_.room_secret;
    } else if (a.role() == "handheld") {
      const PairedDevice* d = auth_.devices ? auth_.devices->find(a.identity()) : nullptr;
      if (!d)
        return refuseWith(id, peer,
                          fmt::format("handheld '{}' is not paired (or was revoked): pair it "
                                      "with roomcast-handheld --pair CODE",
                                      a.identity()),
                          kAuthRefused);
      key = d->token;
    } else {
      return refuseWith(id, peer, fmt::format("unknown role '{}'", a.role()),
                        "unknown role (\"worker\" or \"handheld\")");
    }
    peer.auth = AuthStage::Challenged;
    peer.auth_role = a.role();
    peer.auth_identity = a.identity();
    peer.auth_key = std::move(key);
    peer.counter_nonce = a.counter_nonce();
    peer.nonce = randomBytes(kAuthNonceBytes);
    v1::Envelope env;
    auto* ch = env.mutable_auth_challenge();
    ch->set_nonce(peer.nonce);
    ch->set_mac(editorAuthMac(peer.auth_key, peer.auth_identity, peer.counter_nonce, peer.nonce,
                              peer.link.channel_binding));
    ch->set_realm(room_.name);
    ch->set_protocol_version(kProtocolVersion);
    if (peer.link.send) peer.link.send(env, false);
    return;
  }
  // Second message: the peer's proof over the editor's nonce.
  if (a.role() != peer.auth_role || a.identity() != peer.auth_identity)
    return refuse(id, peer, "role or identity changed during authentication");
  if (!constantTimeEqual(
          a.mac(), clientAuthMac(peer.auth_key, peer.auth_role, peer.auth_identity, peer.nonce,
                                 peer.counter_nonce, peer.link.channel_binding)))
    return refuseWith(
        id, peer,
        fmt::format("wrong proof: {}{}",
                    peer.auth_role == "worker" ? "the worker's key is not the room secret"
                                               : "the handheld's token does not match (pair again)",
                    peer.link.channel_binding.empty()
                        ? ""
                        : ", or the proof was made on another TLS session (a "
                          "relay)"),
        kAuthRefused);
  peer.auth = AuthStage::Done;
  peer.auth_key.clear();
  ++counters_.auth_ok;
  spdlog::info("{} {} from {} authenticated{}; waiting for its hello",
               peer.auth_role == "worker" ? "Worker" : "Handheld", printable(peer.auth_identity),
               peer.address,
               peer.link.channel_binding.empty() ? "" : " (bound to its TLS session)");
}

namespace {
// "127.0.0.5:40112" -> "127.0.0.5", "::1:40112" -> "::1": pairing guesses count per address.
std::string sourceAddress(const std::string& address) {
  const auto colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}
}  // namespace

void PeerAuthenticator::onPairRequest(PeerId id, Peer& peer, const v1::PairRequest& r,
                                      EditorTime now) {
  if (peer.role != PeerRole::Unknown || peer.auth != AuthStage::None)
    return peers_.protocolError(id, peer, v1::Error::ERROR_UNEXPECTED,
                                "PairRequest after authentication began");
  if (!admitVersion(id, peer, r.protocol_version(), "handheld")) return;
  // A guesser's requests while pairing is closed or its address locked out are logged at
  // debug only (counted all the same): one line per wrong code is enough.
  auto refusePairing = [&](v1::Error::Code code, const std::string& why, bool quiet = false) {
    v1::Envelope env;
    env.mutable_pair_response()->set_ok(false);
    env.mutable_pair_response()->set_message(why);
    if (peer.link.send) peer.link.send(env, false);
    ++counters_.pairing_failures;
    spdlog::log(quiet ? spdlog::level::debug : spdlog::level::warn,
                "Pairing refused for connection {} from {} (device '{}'): {}; closed", id,
                peer.address, PairedDevices::cleanName(r.device_id()), why);
    PeerTable::closeWithError(peer, code, why);
  };
  if (!auth_.devices)
    return refusePairing(v1::Error::ERROR_AUTH, "this editor does not pair handhelds");
  if (auto err = PairedDevices::checkId(r.device_id()); !err.empty())
    return refusePairing(v1::Error::ERROR_BAD_VALUE, err);
  const std::string source = sourceAddress(peer.address);
  const PairingCode::Check c = pairing_->check(source, r.code(), now.mono_us);
  switch (c.verdict) {
    case PairingCode::Verdict::Closed:
      return refusePairing(v1::Error::ERROR_AUTH,
                           "pairing is closed: ask the operator to open a pairing window "
                           "(roomcast-editor --pair-window, SIGUSR1 or the dashboard's button)",
                           true);
    case PairingCode::Verdict::LockedOut:
      return refusePairing(v1::Error::ERROR_RATE_LIMIT,
                           fmt::format("too many wrong pairing codes from this address: try "
                                       "again in {:.0f} s",
                                       std::ceil(c.retry_in_s)),
                           true);
    case PairingCode::Verdict::Wrong:
      ++counters_.pairing_wrong_codes;
      return refusePairing(
          v1::Error::ERROR_AUTH,
          c.closed_window
              ? std::string("wrong pairing code; too many in this window: pairing is closed "
                            "until the operator opens a new window")
              : fmt::format("wrong or expired pairing code (this address may try again in "
                            "{:.0f} s)",
                            std::ceil(c.retry_in_s)));
    case PairingCode::Verdict::Right:
      break;
  }
  PairedDevice d;
  d.id = r.device_id();
  d.name = r.name().empty() ? r.device_id() : r.name();
  d.token = randomBytes(kAuthNonceBytes);
  d.paired_unix_s = now.wall_us / 1'000'000;
  const bool again = auth_.devices->find(d.id) != nullptr;
  try {
    auth_.devices->add(d);
  } catch (const std::exception& e) {
    spdlog::error("Cannot save the paired handheld {}: {}", d.id, e.what());
    return refusePairing(v1::Error::ERROR_UNEXPECTED, "the editor cannot save the pairing");
  }
  ++counters_.pairings;
  pairing_->consume(source);
  v1::Envelope env;
  auto* resp = env.mutable_pair_response();
  resp->set_ok(true);
  resp->set_token(d.token);
  resp->set_message("paired with room " + room_.name);
  if (peer.link.send) peer.link.send(env, false);
  spdlog::info(
      "Paired handheld {} ({}) from {}{}, saved in {}; pairing closed, the device "
      "authenticates next",
      d.id, PairedDevices::cleanName(d.name), peer.address,
      again ? " again (its old token is replaced)" : "", auth_.devices->path());
  // The old token's session, if any, and devices another process revoked meanwhile (add()
  // merged the file).
  for (auto& [pid, other] : peers_.all()) {
    if (pid == id || other.closing || other.auth_role != "handheld" ||
        other.auth == AuthStage::None || other.auth_identity != d.id)
      continue;
    spdlog::info("Closing connection {} of handheld {}: the device paired again", pid, d.id);
    PeerTable::closeWithError(other, v1::Error::ERROR_AUTH,
                              "this device paired again: its old token is no longer valid");
  }
  closeRevokedHandhelds();
}

std::string PeerAuthenticator::openPairingWindow(EditorTime now, const std::string& who) {
  if (!pairing_) return {};
  const std::string code = pairing_->open(now.mono_us);
  spdlog::info(
      "Pairing window opened by {} for {:.0f} s (at most {} wrong codes): the code is on the "
      "editor's standard output and its dashboard",
      who, pairing_->params().code_s, pairing_->params().max_failures);
  spdlog::debug("Pairing code {} for handhelds: roomcast-handheld --pair {} --editor HOST:{}", code,
                code, room_.editor.listen_port);
  return code;
}

void PeerAuthenticator::onClose(PeerId id, const Peer& peer, const std::string& reason) {
  if (peer.auth != AuthStage::Challenged || peer.closing) return;
  // The client hung up on the editor's proof: its key differs from ours.
  ++counters_.auth_failures;
  spdlog::warn(
      "Connection {} from {} ({} {}) left during authentication ({}): its key "
      "differs from this editor's{}",
      id, peer.address, peer.auth_role, printable(peer.auth_identity), reason,
      peer.link.channel_binding.empty() ? "" : ", or it met the editor through a relay");
}

void PeerAuthenticator::tick(EditorTime now) {
  if (!auth_.devices) return;
  if (now.mono_us < next_devices_check_us_) return;
  next_devices_check_us_ = now.mono_us + 1'000'000;
  std::string error;
  if (auth_.devices->reloadIfChanged(error)) {
    spdlog::info("Paired handhelds reloaded from {}: {} devices", auth_.devices->path(),
                 auth_.devices->list().size());
    closeRevokedHandhelds();
  } else if (!error.empty()) {
    spdlog::warn("Cannot reload the paired handhelds: {}; keeping the previous list", error);
  }
}

std::string PeerAuthenticator::pairingCode(EditorTime now) const {
  return pairing_ ? pairing_->shown(now.mono_us) : std::string();
}

void PeerAuthenticator::closeRevokedHandhelds() {
  for (auto& [pid, peer] : peers_.all()) {
    if (peer.closing || peer.auth_role != "handheld" || peer.auth == AuthStage::None) continue;
    if (auth_.devices && auth_.devices->find(peer.auth_identity)) continue;
    refuse(pid, peer, fmt::format("handheld '{}' was revoked", peer.auth_identity));
  }
}

bool PeerAuthenticator::revoke(const std::string& id) {
  if (!auth_.devices) return false;
  bool ok = false;
  try {
    ok = auth_.devices->revoke(id);
  } catch (const std::exception& e) {
    spdlog::error("Cannot revoke handheld {}: {}", id, e.what());
    return false;
  }
  if (ok) {
    spdlog::info("Revoked handheld {}; its session (if any) is closed", id);
    closeRevokedHandhelds();
  }
  return ok;
}

}  // namespace roomcast::editor

// libFuzzer target: the editor's Envelope handling (EditorCore::onMessage) driven by hostile
// peers. The input is a list of records [peer (1 byte)] [length (2 bytes LE)] [Envelope bytes];
// a record whose envelope does not parse is skipped (the FrameDecoder has closed such a peer
// already). Peer byte 0xff means "this peer authenticates as the paired handheld", done by the
// harness (the fuzzer cannot compute HMACs), so motion vectors reach the mouse service. The
// first byte chooses whether workers need the room secret (bit 0) and whether a pairing window
// is open (bit 1). Time advances per record and the core ticks, so handshake timeouts, the
// director and the mouse watchdog run too.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/paired_devices.hpp"
#include "roomcast/input/pointer_injector.hpp"

namespace v1 = roomcast::v1;
using namespace roomcast::editor;

namespace {

const std::string kToken(32, 't');
constexpr std::int64_t kStartUs = 1'700'000'000'000'000;

// Editor (wall) time `t`; the monotonic clock started with the run.
EditorTime at(std::int64_t t) {
  return {t, t - kStartUs};
}

struct Fixture {
  roomcast::RoomConfig room;
  std::unique_ptr<PairedDevices> devices;
  Fixture() {
    spdlog::set_level(spdlog::level::off);
    // A room of its own (not config/classroom.yaml, which may gain keys this build lacks).
    room = roomcast::parseRoomConfig(R"(name: fuzz
cameras:
  - id: cam1
    wide: true
    pose: {position_m: [4.0, 5.8, 2.2], look_at_m: [4.0, 1.5, 1.3], hfov_deg: 62}
  - id: cam2
    pose: {position_m: [0.4, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
  - id: cam3
    pose: {position_m: [7.6, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
)",
                                     "fuzz-room.yaml");
    char dir[] = "/tmp/roomcast-fuzz-XXXXXX";
    if (!::mkdtemp(dir)) std::abort();
    devices = std::make_unique<PairedDevices>(std::string(dir) + "/paired");
    devices->add({"fuzz-phone", "fuzz", kToken, 0});
  }
};

void authenticate(EditorCore& core, PeerId id, std::int64_t t, std::string& last_nonce) {
  const std::string counter(32, 'c');
  v1::Envelope e;
  e.mutable_auth_response()->set_role("handheld");
  e.mutable_auth_response()->set_identity("fuzz-phone");
  e.mutable_auth_response()->set_counter_nonce(counter);
  e.mutable_auth_response()->set_protocol_version(roomcast::kProtocolVersion);
  last_nonce.clear();
  core.onMessage(id, e, at(t));
  if (last_nonce.empty()) return;  // refused (already authenticated, closing, ...)
  e.mutable_auth_response()->set_mac(
      roomcast::clientAuthMac(kToken, "handheld", "fuzz-phone", last_nonce, counter));
  core.onMessage(id, e, at(t));
  v1::Envelope h;
  h.mutable_handheld_hello()->set_device_id("fuzz-phone");
  h.mutable_handheld_hello()->set_fps(30);
  core.onMessage(id, h, at(t));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Fixture fixture;
  if (size < 1) return 0;
  const bool secret = data[0] & 1;
  roomcast::input::MouseService mouse(
      roomcast::input::MouseService::Params::fromConfig(fixture.room.mouse),
      std::make_unique<roomcast::input::NullInjector>());
  EditorCore core(fixture.room, {}, {}, &mouse,
                  EditorAuth{secret ? std::string(32, 's') : std::string(), fixture.devices.get()});
  constexpr int kPeers = 4;
  std::string last_nonce;
  bool open[kPeers] = {};
  auto link = [&](int i) {
    (void)i;
    PeerLink l;
    l.send = [&last_nonce](const v1::Envelope& e, bool) {
      if (e.has_auth_challenge()) last_nonce = e.auth_challenge().nonce();
      return true;
    };
    l.close = [](const std::string&) {};
    return l;
  };
  std::int64_t t = kStartUs;
  // Bit 1: a pairing window is open (wrong codes, lockouts, the window closing are reached).
  if (data[0] & 2) core.openPairingWindow(at(t), "fuzz");
  std::size_t pos = 1;
  while (pos + 3 <= size) {
    const std::uint8_t who = data[pos];
    const std::size_t len = data[pos + 1] | (static_cast<std::size_t>(data[pos + 2]) << 8);
    pos += 3;
    const std::size_t n = std::min(len, size - pos);
    const int peer = who % kPeers;
    if (!open[peer]) {
      core.onConnect(static_cast<PeerId>(peer), link(peer), "fuzz", at(t));
      open[peer] = true;
    }
    if (who == 0xff) {
      authenticate(core, static_cast<PeerId>(peer), t, last_nonce);
    } else if (who >= 0xf0) {  // the peer goes away
      core.onClose(static_cast<PeerId>(peer), "fuzz close", at(t));
      open[peer] = false;
    } else {
      v1::Envelope env;
      if (env.ParseFromArray(data + pos, static_cast<int>(n))) core.onMessage(peer, env, at(t));
    }
    pos += n;
    t += 5'000 + (who & 0x0f) * 40'000;  // up to ~0.6 s per record
    core.tick(at(t));
  }
  (void)core.stateJson(at(t));
  for (int i = 0; i < kPeers; ++i)
    if (open[i]) core.onClose(static_cast<PeerId>(i), "fuzz end", at(t));
  return 0;
}

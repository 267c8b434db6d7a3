// Authentication and pairing in the editor's protocol logic, without sockets: workers prove
// the room secret (and the editor proves it back), hellos without authentication are closed
// and counted, handhelds pair with the 6-digit code (wrong codes pause pairing), authenticate
// with their token, and move the pointer only then; a revoked handheld is closed.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "fake_peer.hpp"
#include "roomcast/common/auth.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/paired_devices.hpp"
#include "roomcast/input/pointer_injector.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
const std::string kSecret = "0123456789abcdef-room-secret";

using fake::FakePeer;
using fake::workerHello;

// Counts what reaches the pointer.
class RecordingInjector final : public roomcast::input::PointerInjector {
 public:
  explicit RecordingInjector(int* moves) : moves_(moves) {}
  std::string name() const override { return "recording"; }
  int open() override {
    state_ = State::Open;
    return 0;
  }
  void close() override { state_ = State::Closed; }
  State state() const override { return state_; }
  int inject(const roomcast::input::PointerReport& r) override {
    if (r.dx_px != 0 || r.dy_px != 0) ++*moves_;
    return 0;
  }

 private:
  int* moves_;
  State state_ = State::Closed;
};

roomcast::RoomConfig room() {
  auto r = fake::classroom();
  r.editor.pairing_max_failures = 3;
  r.editor.pairing_lockout_s = 30;
  return r;
}

v1::Envelope handheldHello(const std::string& id) {
  v1::Envelope e;
  e.mutable_handheld_hello()->set_device_id(id);
  e.mutable_handheld_hello()->set_name(id);
  e.mutable_handheld_hello()->set_fps(30);
  return e;
}

v1::Envelope motion(float dx) {
  v1::Envelope e;
  e.mutable_motion_vector()->set_dx_px(dx);
  e.mutable_motion_vector()->set_dy_px(dx);
  e.mutable_motion_vector()->set_confidence(1);
  return e;
}

// Runs the client side of the handshake with `key`; returns whether the editor's proof held.
bool authenticate(EditorCore& core, PeerId id, FakePeer& p, const std::string& role,
                  const std::string& identity, const std::string& key, std::int64_t t) {
  const std::string counter = roomcast::randomBytes(roomcast::kAuthNonceBytes);
  v1::Envelope a;
  a.mutable_auth_response()->set_role(role);
  a.mutable_auth_response()->set_identity(identity);
  a.mutable_auth_response()->set_counter_nonce(counter);
  a.mutable_auth_response()->set_protocol_version(roomcast::kProtocolVersion);
  const std::size_t before = p.sent.size();
  core.onMessage(id, a, fake::at(t));
  if (p.sent.size() == before || !p.sent.back().has_auth_challenge()) return false;
  const auto ch = p.sent.back().auth_challenge();
  const bool editor_ok = ch.mac() == roomcast::editorAuthMac(key, identity, counter, ch.nonce());
  v1::Envelope b;
  b.mutable_auth_response()->set_role(role);
  b.mutable_auth_response()->set_identity(identity);
  b.mutable_auth_response()->set_mac(
      roomcast::clientAuthMac(key, role, identity, ch.nonce(), counter));
  core.onMessage(id, b, fake::at(t));
  return editor_ok;
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/roomcast-auth-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

}  // namespace

TEST(EditorAuth, WorkerWithTheRoomSecretIsServedAndTheEditorProvesItself) {
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  EXPECT_TRUE(authenticate(core, 1, p, "worker", "cam1", kSecret, kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  ASSERT_TRUE(p.sent.back().has_worker_config() || p.sent.back().has_stream_control());
  EXPECT_TRUE(p.closed.empty());
  EXPECT_EQ(core.counters().auth_ok, 1u);
}

TEST(EditorAuth, WrongKeyNoAuthAndAnotherCameraAreClosedAndCounted) {
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
  FakePeer wrong, none, other, good;
  core.onConnect(1, wrong.link(), "a", fake::at(kT0));
  // A fake worker cannot check the editor's proof with the wrong key...
  EXPECT_FALSE(authenticate(core, 1, wrong, "worker", "cam1", "not-the-room-secret!", kT0));
  // ... and its own proof fails.
  EXPECT_EQ(wrong.closed.size(), 1u);
  EXPECT_EQ(wrong.lastError(), v1::Error::ERROR_AUTH);
  core.onConnect(2, none.link(), "b", fake::at(kT0));
  core.onMessage(2, workerHello("cam2"), fake::at(kT0));
  EXPECT_EQ(none.closed.size(), 1u);
  EXPECT_EQ(none.lastError(), v1::Error::ERROR_AUTH);
  // Authenticated as cam1, hello as cam3: refused.
  core.onConnect(3, other.link(), "c", fake::at(kT0));
  authenticate(core, 3, other, "worker", "cam1", kSecret, kT0);
  core.onMessage(3, workerHello("cam3"), fake::at(kT0));
  EXPECT_EQ(other.closed.size(), 1u);
  // Everyone else keeps going.
  core.onConnect(4, good.link(), "d", fake::at(kT0));
  authenticate(core, 4, good, "worker", "cam2", kSecret, kT0);
  core.onMessage(4, workerHello("cam2"), fake::at(kT0));
  EXPECT_TRUE(good.closed.empty());
  const auto c = core.counters();
  EXPECT_EQ(c.auth_failures, 2u);
  EXPECT_EQ(c.unauthenticated, 1u);
  EXPECT_EQ(c.auth_ok, 2u);
  const auto state = core.stateJson(fake::at(kT0));
  EXPECT_EQ(state["auth"]["failures"], 2);
  EXPECT_EQ(state["auth"]["unauthenticated"], 1);
}

TEST(EditorAuth, MalformedAuthMessagesAreRefused) {
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
  FakePeer a, b, c;
  v1::Envelope e;
  e.mutable_auth_response()->set_role("worker");
  e.mutable_auth_response()->set_identity("cam1");
  e.mutable_auth_response()->set_counter_nonce("short");
  core.onConnect(1, a.link(), "a", fake::at(kT0));
  core.onMessage(1, e, fake::at(kT0));
  EXPECT_EQ(a.closed.size(), 1u);
  e.mutable_auth_response()->set_counter_nonce(std::string(32, 'x'));
  e.mutable_auth_response()->set_role("admin");
  core.onConnect(2, b.link(), "b", fake::at(kT0));
  core.onMessage(2, e, fake::at(kT0));
  EXPECT_EQ(b.closed.size(), 1u);
  e.mutable_auth_response()->set_role("worker");
  e.mutable_auth_response()->set_identity("cam9");  // not in the room
  core.onConnect(3, c.link(), "c", fake::at(kT0));
  core.onMessage(3, e, fake::at(kT0));
  EXPECT_EQ(c.closed.size(), 1u);
}

TEST(EditorAuth, WithoutARoomSecretWorkersSendTheirHelloDirectly) {
  EditorCore core(room(), {}, {});
  FakePeer p, q;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  core.onMessage(1, workerHello("cam1"), fake::at(kT0));
  EXPECT_TRUE(p.closed.empty());
  // A worker that wants to authenticate is told this editor has no secret.
  core.onConnect(2, q.link(), "b", fake::at(kT0));
  EXPECT_FALSE(authenticate(core, 2, q, "worker", "cam2", kSecret, kT0));
  EXPECT_EQ(q.lastError(), v1::Error::ERROR_AUTH);
}

TEST(EditorAuth, HandheldPairsAuthenticatesAndOnlyThenMovesThePointer) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  ASSERT_EQ(devices.load(), "");
  int moves = 0;
  roomcast::input::MouseService mouse(
      roomcast::input::MouseService::Params::fromConfig(room().mouse),
      std::make_unique<RecordingInjector>(&moves));
  EditorCore core(room(), {}, {}, &mouse, EditorAuth{"", &devices});

  // Not paired: its hello is refused and its vectors never reach the pointer.
  FakePeer stranger;
  core.onConnect(1, stranger.link(), "s", fake::at(kT0));
  core.onMessage(1, handheldHello("phone"), fake::at(kT0));
  core.onMessage(1, motion(20), fake::at(kT0));
  core.onMessage(1, motion(20), fake::at(kT0));
  EXPECT_EQ(stranger.lastError(), v1::Error::ERROR_AUTH);
  EXPECT_EQ(moves, 0);
  EXPECT_EQ(mouse.counters().vectors, 0u);
  // Claiming a device that is not paired fails at the first step.
  FakePeer claim;
  core.onConnect(2, claim.link(), "c", fake::at(kT0));
  EXPECT_FALSE(authenticate(core, 2, claim, "handheld", "phone", std::string(32, 'k'), kT0));
  EXPECT_EQ(claim.closed.size(), 1u);

  // Pairing with the code shown on the console.
  const std::string code = core.pairingCode(fake::at(kT0));
  ASSERT_EQ(code.size(), 6u);
  FakePeer phone;
  core.onConnect(3, phone.link(), "p", fake::at(kT0));
  v1::Envelope pr;
  pr.mutable_pair_request()->set_device_id("phone");
  pr.mutable_pair_request()->set_name("Front row phone");
  pr.mutable_pair_request()->set_code(code);
  pr.mutable_pair_request()->set_protocol_version(roomcast::kProtocolVersion);
  core.onMessage(3, pr, fake::at(kT0));
  ASSERT_TRUE(phone.sent.back().has_pair_response());
  ASSERT_TRUE(phone.sent.back().pair_response().ok());
  const std::string token = phone.sent.back().pair_response().token();
  EXPECT_EQ(token.size(), 32u);
  EXPECT_NE(core.pairingCode(fake::at(kT0)), code);  // a code pairs one device
  ASSERT_NE(devices.find("phone"), nullptr);
  struct stat st {};
  ASSERT_EQ(::stat(devices.path().c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);

  EXPECT_TRUE(authenticate(core, 3, phone, "handheld", "phone", token, kT0));
  core.onMessage(3, handheldHello("phone"), fake::at(kT0));
  ASSERT_TRUE(phone.sent.back().has_handheld_status());
  EXPECT_EQ(phone.sent.back().handheld_status().state(), v1::HandheldStatus::STATE_CONTROLLING);
  core.onMessage(3, motion(20), fake::at(kT0));
  EXPECT_GT(moves, 0);
  auto state = core.stateJson(fake::at(kT0));
  ASSERT_EQ(state["paired_handhelds"].size(), 1u);
  EXPECT_EQ(state["paired_handhelds"][0]["id"], "phone");
  EXPECT_EQ(state["paired_handhelds"][0]["connected"], true);
  EXPECT_EQ(state["pairing"]["code"].get<std::string>().size(), 6u);

  // A reconnection with a stale token is refused.
  FakePeer stale;
  core.onConnect(4, stale.link(), "p2", fake::at(kT0));
  EXPECT_TRUE(authenticate(core, 4, stale, "handheld", "phone", std::string(32, 'z'), kT0) ==
              false);
  EXPECT_EQ(stale.closed.size(), 1u);

  // Revoked: the session closes and the device is gone from the file.
  EXPECT_TRUE(core.revokeHandheld("phone", fake::at(kT0)));
  EXPECT_EQ(phone.closed.size(), 1u);
  PairedDevices reread(devices.path());
  ASSERT_EQ(reread.load(), "");
  EXPECT_EQ(reread.find("phone"), nullptr);
  EXPECT_FALSE(core.revokeHandheld("phone", fake::at(kT0)));
}

TEST(EditorAuth, WrongPairingCodesPausePairing) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{"", &devices});
  const std::string code = core.pairingCode(fake::at(kT0));
  const std::string wrong = code == "000000" ? "111111" : "000000";
  auto pair = [&](PeerId id, const std::string& c, std::int64_t t) {
    FakePeer p;
    core.onConnect(id, p.link(), "x", fake::at(t));
    v1::Envelope pr;
    pr.mutable_pair_request()->set_device_id("tablet");
    pr.mutable_pair_request()->set_code(c);
    pr.mutable_pair_request()->set_protocol_version(roomcast::kProtocolVersion);
    core.onMessage(id, pr, fake::at(t));
    EXPECT_EQ(p.closed.size(), p.sent.back().pair_response().ok() ? 0u : 1u);
    return std::make_pair(p.sent.at(0).pair_response().ok(), p.lastError());
  };
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(pair(10 + i, wrong, kT0).first);
  // Paused: even the right (old) code is refused, with a rate-limit error.
  auto r = pair(20, code, kT0 + 1'000'000);
  EXPECT_FALSE(r.first);
  EXPECT_EQ(r.second, v1::Error::ERROR_RATE_LIMIT);
  EXPECT_EQ(core.pairingCode(fake::at(kT0 + 1'000'000)), "");
  EXPECT_EQ(core.counters().pairing_failures, 4u);
  // After the pause a new code works.
  const std::int64_t later = kT0 + 31'000'000;
  const std::string fresh = core.pairingCode(fake::at(later));
  ASSERT_EQ(fresh.size(), 6u);
  EXPECT_TRUE(pair(30, fresh, later).first);
  // An expired code is refused.
  const std::string next = core.pairingCode(fake::at(later));
  EXPECT_FALSE(pair(31, next, later + 301'000'000).first);
}

TEST(PairedDevices, FileRoundTripAndInsecureModeIsRefused) {
  TempDir dir;
  const std::string path = (dir.path / "paired").string();
  PairedDevices a(path);
  ASSERT_EQ(a.load(), "");
  a.add({"tab-1", "Tablet\nwith newline", std::string(32, 'q'), 1700000000});
  PairedDevices b(path);
  ASSERT_EQ(b.load(), "");
  ASSERT_NE(b.find("tab-1"), nullptr);
  EXPECT_EQ(b.find("tab-1")->token, std::string(32, 'q'));
  EXPECT_EQ(b.find("tab-1")->name, "Tablet?with newline");
  EXPECT_NE(PairedDevices::checkId("bad id"), "");
  // Another process revokes: the first notices.
  ASSERT_TRUE(b.revoke("tab-1"));
  std::string err;
  // mtime granularity: make the change visible even within one clock tick.
  EXPECT_TRUE(a.reloadIfChanged(err) || a.find("tab-1") == nullptr) << err;
  EXPECT_EQ(a.find("tab-1"), nullptr);
  ::chmod(path.c_str(), 0644);
  PairedDevices c(path);
  EXPECT_NE(c.load().find("chmod 600"), std::string::npos);
}

TEST(Auth, SecretFilesMacsAndCodes) {
  TempDir dir;
  const std::string key = (dir.path / "room.key").string();
  roomcast::writeSecretFile(key, "a-room-secret-of-enough-bytes\n");
  struct stat st {};
  ASSERT_EQ(::stat(key.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(roomcast::readSecretFile(key), "a-room-secret-of-enough-bytes");
  ::chmod(key.c_str(), 0640);  // a group shared by the services is fine
  EXPECT_NO_THROW(roomcast::readSecretFile(key));
  ::chmod(key.c_str(), 0644);
  try {
    roomcast::readSecretFile(key);
    FAIL() << "a world-readable key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mode 0644"), std::string::npos) << e.what();
  }
  const std::string short_key = (dir.path / "short.key").string();
  roomcast::writeSecretFile(short_key, "short");
  EXPECT_THROW(roomcast::readSecretFile(short_key), std::runtime_error);
  EXPECT_THROW(roomcast::readSecretFile((dir.path / "missing").string()), std::runtime_error);

  // RFC 4231 test case 2.
  EXPECT_EQ(roomcast::toHex(roomcast::hmacSha256("Jefe", "what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  bool ok = false;
  EXPECT_EQ(roomcast::fromHex("00ff10", ok), std::string("\x00\xff\x10", 3));
  EXPECT_TRUE(ok);
  roomcast::fromHex("0g", ok);
  EXPECT_FALSE(ok);
  const std::string code = roomcast::randomDigits(6);
  EXPECT_EQ(code.size(), 6u);
  EXPECT_EQ(code.find_first_not_of("0123456789"), std::string::npos);
  EXPECT_TRUE(roomcast::isLoopbackHost("127.0.0.1"));
  EXPECT_FALSE(roomcast::isLoopbackHost("0.0.0.0"));
}

// Hostile values from an authenticated handheld: NaN, infinite or absurd motion vectors, IMU
// samples and face observations are rejected and counted; the connection stays, the pointer
// does not move.
TEST(EditorAuth, AbsurdHandheldValuesAreRejectedAndCounted) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  devices.add({"phone", "phone", std::string(32, 'p'), 0});
  int moves = 0;
  roomcast::input::MouseService mouse(
      roomcast::input::MouseService::Params::fromConfig(room().mouse),
      std::make_unique<RecordingInjector>(&moves));
  EditorCore core(room(), {}, {}, &mouse, EditorAuth{"", &devices});
  FakePeer p;
  core.onConnect(1, p.link(), "p", fake::at(kT0));
  ASSERT_TRUE(authenticate(core, 1, p, "handheld", "phone", std::string(32, 'p'), kT0));
  core.onMessage(1, handheldHello("phone"), fake::at(kT0));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  core.onMessage(1, motion(nan), fake::at(kT0));
  core.onMessage(1, motion(inf), fake::at(kT0));
  core.onMessage(1, motion(1e9f), fake::at(kT0));
  v1::Envelope imu;
  imu.mutable_imu_sample()->set_ay(nan);
  core.onMessage(1, imu, fake::at(kT0));
  imu.mutable_imu_sample()->set_ay(9.8f);
  imu.mutable_imu_sample()->set_gz(1e6f);
  core.onMessage(1, imu, fake::at(kT0));
  v1::Envelope face;
  face.mutable_face_observation()->set_x_px(inf);
  core.onMessage(1, face, fake::at(kT0));
  face.mutable_face_observation()->set_x_px(10);
  face.mutable_face_observation()->set_roll_deg(nan);
  core.onMessage(1, face, fake::at(kT0));
  EXPECT_EQ(moves, 0);
  EXPECT_EQ(core.counters().rejected_values, 7u);
  EXPECT_TRUE(p.closed.empty());
  // A sane sample and vector still go through.
  imu.mutable_imu_sample()->set_gz(0.5f);
  core.onMessage(1, imu, fake::at(kT0));
  core.onMessage(1, motion(5), fake::at(kT0));
  EXPECT_EQ(core.counters().rejected_values, 7u);
  EXPECT_GT(moves, 0);
}

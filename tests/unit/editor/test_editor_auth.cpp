// Authentication and pairing in the editor's protocol logic, without sockets: workers prove
// the room secret (and the editor proves it back), hellos without authentication are closed
// and counted, handhelds pair with the 6-digit code of an open window (wrong codes lock
// their address out and close the window), authenticate
// with their token, and move the pointer only then; a revoked handheld is closed.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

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

  // Pairing is closed until an operator opens a window: a PairRequest is refused.
  EXPECT_EQ(core.pairingCode(fake::at(kT0)), "");
  {
    FakePeer early;
    core.onConnect(9, early.link(), "e", fake::at(kT0));
    v1::Envelope pr;
    pr.mutable_pair_request()->set_device_id("phone");
    pr.mutable_pair_request()->set_code("123456");
    pr.mutable_pair_request()->set_protocol_version(roomcast::kProtocolVersion);
    core.onMessage(9, pr, fake::at(kT0));
    ASSERT_TRUE(early.sent.at(0).has_pair_response());
    EXPECT_FALSE(early.sent.at(0).pair_response().ok());
    EXPECT_NE(early.sent.at(0).pair_response().message().find("pairing is closed"),
              std::string::npos);
    EXPECT_EQ(early.closed.size(), 1u);
    EXPECT_EQ(core.counters().pairing_failures, 1u);
    EXPECT_EQ(core.counters().pairing_wrong_codes, 0u);
  }
  // Pairing with the code of the window the operator opened.
  const std::string code = core.openPairingWindow(fake::at(kT0), "test");
  ASSERT_EQ(code.size(), 6u);
  EXPECT_EQ(core.pairingCode(fake::at(kT0)), code);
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
  EXPECT_EQ(core.pairingCode(fake::at(kT0)), "");  // a window pairs one device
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
  EXPECT_EQ(state["pairing"]["code"], "");
  EXPECT_EQ(state["pairing"]["open"], false);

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

// Sends a PairRequest for `device` from `address` on a new connection; returns the answer
// and the error the connection was closed with.
struct PairResult {
  bool ok = false;
  std::string message, token;
  v1::Error::Code error = v1::Error::CODE_UNSPECIFIED;
};
PairResult pairOnce(EditorCore& core, PeerId id, const std::string& address,
                    const std::string& device, const std::string& code, std::int64_t t) {
  FakePeer p;
  core.onConnect(id, p.link(), address, fake::at(t));
  v1::Envelope pr;
  pr.mutable_pair_request()->set_device_id(device);
  pr.mutable_pair_request()->set_code(code);
  pr.mutable_pair_request()->set_protocol_version(roomcast::kProtocolVersion);
  core.onMessage(id, pr, fake::at(t));
  PairResult r;
  const auto& resp = p.sent.at(0).pair_response();
  r.ok = resp.ok();
  r.message = resp.message();
  r.token = resp.token();
  EXPECT_EQ(p.closed.size(), r.ok ? 0u : 1u);
  if (!r.ok) r.error = p.lastError().value_or(v1::Error::CODE_UNSPECIFIED);
  core.onClose(id, "gone", fake::at(t));
  return r;
}

TEST(EditorAuth, WrongPairingCodesLockTheSourceOutAndCloseTheWindow) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{"", &devices});
  const std::string code = core.openPairingWindow(fake::at(kT0), "test");
  const std::string wrong = code == "000000" ? "111111" : "000000";
  // A wrong code locks its address out (30 s here): its next try, even right, is refused
  // with a rate-limit error and is not compared.
  auto r = pairOnce(core, 10, "10.0.0.1:4000", "tablet", wrong, kT0);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, v1::Error::ERROR_AUTH);
  EXPECT_NE(r.message.find("try again in 30 s"), std::string::npos) << r.message;
  r = pairOnce(core, 11, "10.0.0.1:4001", "tablet", code, kT0 + 1'000'000);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, v1::Error::ERROR_RATE_LIMIT);
  EXPECT_NE(r.message.find("try again in 29 s"), std::string::npos) << r.message;
  // Two more wrong codes from other addresses use up the window (max_failures 3): it closes.
  EXPECT_FALSE(pairOnce(core, 12, "10.0.0.2:4000", "tablet", wrong, kT0).ok);
  r = pairOnce(core, 13, "10.0.0.3:4000", "tablet", wrong, kT0);
  EXPECT_NE(r.message.find("pairing is closed until the operator opens a new window"),
            std::string::npos)
      << r.message;
  EXPECT_EQ(core.pairingCode(fake::at(kT0)), "");
  r = pairOnce(core, 14, "10.0.0.4:4000", "tablet", code, kT0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("pairing is closed"), std::string::npos);
  EXPECT_EQ(core.counters().pairing_failures, 5u);
  EXPECT_EQ(core.counters().pairing_wrong_codes, 3u);
  const auto state = core.stateJson(fake::at(kT0));
  EXPECT_EQ(state["pairing"]["open"], false);
  EXPECT_EQ(state["pairing"]["wrong_codes"], 3);
  EXPECT_EQ(state["pairing"]["locked_sources"], 3);
  // A new window pairs from an address that did not guess.
  const std::string fresh = core.openPairingWindow(fake::at(kT0 + 2'000'000), "test");
  EXPECT_TRUE(pairOnce(core, 20, "10.0.0.9:4000", "tablet", fresh, kT0 + 2'000'000).ok);
  // An expired window is closed.
  const std::string late = core.openPairingWindow(fake::at(kT0 + 3'000'000), "test");
  EXPECT_FALSE(pairOnce(core, 21, "10.0.0.8:4000", "tablet-2", late, kT0 + 304'000'000).ok);
}

// The code is for the operator (standard output, the authenticated dashboard), not for the
// log, which more people read: at info level no line carries it.
TEST(EditorAuth, ThePairingCodeIsNotLoggedAtInfoLevel) {
  std::ostringstream captured;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(captured);
  auto previous = spdlog::default_logger();
  auto logger = std::make_shared<spdlog::logger>("capture", sink);
  logger->set_level(spdlog::level::info);
  logger->set_pattern("%l %v");
  spdlog::set_default_logger(logger);
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  std::string code;
  {
    EditorCore core(room(), {}, {}, nullptr, EditorAuth{"", &devices});
    for (int i = 0; i < 3; ++i) core.tick(fake::at(kT0 + i * 1'000'000));
    code = core.openPairingWindow(fake::at(kT0), "test");
    EXPECT_FALSE(pairOnce(core, 1, "10.0.0.1:1", "tablet", code == "000000" ? "1" : "0", kT0).ok);
    EXPECT_TRUE(pairOnce(core, 2, "10.0.0.2:1", "tablet", code, kT0).ok);
  }
  spdlog::set_default_logger(previous);
  ASSERT_EQ(code.size(), 6u);
  EXPECT_NE(captured.str().find("Pairing window opened by test"), std::string::npos)
      << captured.str();
  EXPECT_EQ(captured.str().find(code), std::string::npos) << captured.str();
}

// Pairing a known device id again gives it a new token and ends the session of the old
// one; the old token no longer authenticates.
TEST(EditorAuth, RepairingADeviceReplacesItsTokenAndClosesItsOldSession) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  EditorCore core(room(), {}, {}, nullptr, EditorAuth{"", &devices});
  auto first =
      pairOnce(core, 1, "10.0.0.1:1", "phone", core.openPairingWindow(fake::at(kT0), "test"), kT0);
  ASSERT_TRUE(first.ok);
  FakePeer old_session;
  core.onConnect(2, old_session.link(), "10.0.0.1:2", fake::at(kT0));
  ASSERT_TRUE(authenticate(core, 2, old_session, "handheld", "phone", first.token, kT0));
  core.onMessage(2, handheldHello("phone"), fake::at(kT0));
  EXPECT_TRUE(old_session.closed.empty());

  auto second =
      pairOnce(core, 3, "10.0.0.7:1", "phone", core.openPairingWindow(fake::at(kT0), "test"), kT0);
  ASSERT_TRUE(second.ok);
  EXPECT_NE(second.token, first.token);
  ASSERT_EQ(old_session.closed.size(), 1u);
  EXPECT_EQ(old_session.lastError(), v1::Error::ERROR_AUTH);
  ASSERT_EQ(devices.list().size(), 1u);
  EXPECT_EQ(devices.find("phone")->token, second.token);
  FakePeer stale;
  core.onConnect(4, stale.link(), "10.0.0.1:3", fake::at(kT0));
  EXPECT_FALSE(authenticate(core, 4, stale, "handheld", "phone", first.token, kT0));
  FakePeer fresh;
  core.onConnect(5, fresh.link(), "10.0.0.7:2", fake::at(kT0));
  EXPECT_TRUE(authenticate(core, 5, fresh, "handheld", "phone", second.token, kT0));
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

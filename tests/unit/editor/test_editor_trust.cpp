// The editor's side of issue 28's trust items, without sockets: the protocol version in the
// first message (another version or none is refused with both versions named), the proofs
// bound to the connection's TLS channel binding (a relayed handshake fails), pre-authentication
// error texts that name no camera, device or file (the log has them), and peer strings in the
// log escaped and capped.
#include <filesystem>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "fake_peer.hpp"
#include "roomcast/common/auth.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/editor/editor_core.hpp"
#include "roomcast/editor/paired_devices.hpp"

using namespace roomcast::editor;
namespace v1 = roomcast::v1;
using fake::FakePeer;

namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
const std::string kSecret = "0123456789abcdef-room-secret";

// Everything the editor logs at info and above while it lives, as text.
struct LogCapture {
  std::ostringstream text;
  std::shared_ptr<spdlog::logger> previous = spdlog::default_logger();
  LogCapture() {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text);
    sink->set_pattern("%v");
    auto logger = std::make_shared<spdlog::logger>("capture", sink);
    logger->set_level(spdlog::level::info);
    spdlog::set_default_logger(logger);
  }
  ~LogCapture() { spdlog::set_default_logger(previous); }
  std::string str() const { return text.str(); }
};

v1::Envelope authStart(const std::string& role, const std::string& identity,
                       const std::string& counter, std::uint32_t version) {
  v1::Envelope a;
  a.mutable_auth_response()->set_role(role);
  a.mutable_auth_response()->set_identity(identity);
  a.mutable_auth_response()->set_counter_nonce(counter);
  a.mutable_auth_response()->set_protocol_version(version);
  return a;
}

// The last Error's text sent to `p` ("" when none).
std::string lastErrorText(const FakePeer& p) {
  for (auto it = p.sent.rbegin(); it != p.sent.rend(); ++it)
    if (it->has_error()) return it->error().message();
  return "";
}

// A link that reports `binding` as its TLS channel binding.
roomcast::editor::PeerLink boundLink(FakePeer& p, const std::string& binding) {
  auto link = p.link();
  link.channel_binding = binding;
  return link;
}

// The client's side of the handshake on a channel whose binding it sees as `binding`; true
// when the editor's proof held for it. The editor's verdict is in p.closed / counters.
bool authenticateOn(EditorCore& core, PeerId id, FakePeer& p, const std::string& binding) {
  const std::string counter = roomcast::randomBytes(roomcast::kAuthNonceBytes);
  core.onMessage(id, authStart("worker", "cam1", counter, roomcast::kProtocolVersion),
                 fake::at(kT0));
  if (p.sent.empty() || !p.sent.back().has_auth_challenge()) return false;
  const auto ch = p.sent.back().auth_challenge();
  const bool editor_ok =
      ch.mac() == roomcast::editorAuthMac(kSecret, "cam1", counter, ch.nonce(), binding);
  v1::Envelope b;
  b.mutable_auth_response()->set_role("worker");
  b.mutable_auth_response()->set_identity("cam1");
  b.mutable_auth_response()->set_mac(
      roomcast::clientAuthMac(kSecret, "worker", "cam1", ch.nonce(), counter, binding));
  core.onMessage(id, b, fake::at(kT0));
  return editor_ok;
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/roomcast-trust-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

}  // namespace

TEST(ProtocolVersion, TheEditorAnswersWithItsVersion) {
  EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
  FakePeer p;
  core.onConnect(1, p.link(), "a", fake::at(kT0));
  core.onMessage(1, authStart("worker", "cam1", std::string(32, 'c'), roomcast::kProtocolVersion),
                 fake::at(kT0));
  ASSERT_TRUE(p.sent.back().has_auth_challenge());
  EXPECT_EQ(p.sent.back().auth_challenge().protocol_version(), roomcast::kProtocolVersion);
  EXPECT_TRUE(p.closed.empty());
}

TEST(ProtocolVersion, ClientsOfAnotherVersionOrNoneAreRefusedNamingBoth) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  ASSERT_EQ(devices.load(), "");
  EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, &devices});
  struct Case {
    v1::Envelope first;
    std::string expect;
  };
  v1::Envelope pair;
  pair.mutable_pair_request()->set_device_id("tablet");
  pair.mutable_pair_request()->set_code("000000");  // a release before versions: no field
  const std::vector<Case> cases = {
      {authStart("worker", "cam1", std::string(32, 'c'), 1),
       "the worker speaks protocol version 1, this editor speaks 2"},
      {authStart("worker", "cam1", std::string(32, 'c'), 3),
       "the worker speaks protocol version 3, this editor speaks 2"},
      {authStart("handheld", "tablet", std::string(32, 'c'), 0),
       "the handheld sends no protocol version"},
      {pair, "the handheld sends no protocol version"},
  };
  PeerId id = 1;
  for (const auto& c : cases) {
    FakePeer p;
    core.onConnect(id, p.link(), "a", fake::at(kT0));
    core.onMessage(id, c.first, fake::at(kT0));
    ++id;
    ASSERT_EQ(p.closed.size(), 1u) << c.expect;
    EXPECT_EQ(p.lastError(), v1::Error::ERROR_PROTOCOL_VERSION) << c.expect;
    EXPECT_NE(lastErrorText(p).find(c.expect), std::string::npos) << lastErrorText(p);
    EXPECT_NE(lastErrorText(p).find("2"), std::string::npos);
    for (const auto& e : p.sent) EXPECT_FALSE(e.has_auth_challenge() || e.has_pair_response());
  }
  EXPECT_EQ(core.counters().auth_ok, 0u);
}

TEST(ProtocolVersion, AWorkerHelloWithoutAuthenticationCarriesTheVersion) {
  EditorCore core(fake::classroom(), {}, {});  // no room secret: the hello comes first
  FakePeer old, none, current;
  auto hello = fake::workerHello("cam1");
  hello.mutable_worker_hello()->set_protocol_version(1);
  core.onConnect(1, old.link(), "a", fake::at(kT0));
  core.onMessage(1, hello, fake::at(kT0));
  EXPECT_EQ(old.lastError(), v1::Error::ERROR_PROTOCOL_VERSION);
  EXPECT_NE(lastErrorText(old).find("the worker speaks protocol version 1, this editor speaks 2"),
            std::string::npos)
      << lastErrorText(old);
  hello.mutable_worker_hello()->clear_protocol_version();
  core.onConnect(2, none.link(), "b", fake::at(kT0));
  core.onMessage(2, hello, fake::at(kT0));
  EXPECT_EQ(none.lastError(), v1::Error::ERROR_PROTOCOL_VERSION);
  core.onConnect(3, current.link(), "c", fake::at(kT0));
  core.onMessage(3, fake::workerHello("cam1"), fake::at(kT0));
  EXPECT_TRUE(current.closed.empty());
  ASSERT_FALSE(current.sent.empty());
}

TEST(ChannelBinding, ProofsMadeOnAnotherTlsSessionFailOnBothSides) {
  const std::string editor_side(32, 'E'), client_side(32, 'C');
  {
    // A relay: the editor's session and the client's are different TLS sessions.
    EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
    FakePeer p;
    core.onConnect(1, boundLink(p, editor_side), "relay", fake::at(kT0));
    EXPECT_FALSE(authenticateOn(core, 1, p, client_side));  // the client refuses the editor
    ASSERT_EQ(p.closed.size(), 1u);                         // the editor refuses the client
    EXPECT_EQ(p.lastError(), v1::Error::ERROR_AUTH);
    EXPECT_EQ(core.counters().auth_ok, 0u);
    EXPECT_EQ(core.counters().auth_failures, 1u);
  }
  {
    // TLS towards the client, plain towards the editor (or the other way): refused too.
    EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
    FakePeer p;
    core.onConnect(1, p.link(), "relay", fake::at(kT0));
    EXPECT_FALSE(authenticateOn(core, 1, p, client_side));
    EXPECT_EQ(p.closed.size(), 1u);
  }
  {
    // One TLS session end to end: served.
    EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
    FakePeer p;
    core.onConnect(1, boundLink(p, editor_side), "worker", fake::at(kT0));
    EXPECT_TRUE(authenticateOn(core, 1, p, editor_side));
    EXPECT_TRUE(p.closed.empty());
    EXPECT_EQ(core.counters().auth_ok, 1u);
  }
  {
    // Plain TCP (no binding on either side) authenticates as before: relayable, documented.
    EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, nullptr});
    FakePeer p;
    core.onConnect(1, p.link(), "worker", fake::at(kT0));
    EXPECT_TRUE(authenticateOn(core, 1, p, ""));
    EXPECT_TRUE(p.closed.empty());
  }
}

TEST(PreAuthErrors, NameNoCameraDeviceOrFileButTheLogDoes) {
  const auto room = fake::classroom();
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  ASSERT_EQ(devices.load(), "");
  devices.add({"phone-a", "A", std::string(32, 't'), 0});
  LogCapture log;
  EditorCore core(room, {}, {}, nullptr, EditorAuth{kSecret, &devices});
  const std::string counter(32, 'c');
  std::vector<std::string> texts;
  auto refusedText = [&](PeerId id, const v1::Envelope& first) {
    FakePeer p;
    core.onConnect(id, p.link(), "10.0.0.9:5000", fake::at(kT0));
    core.onMessage(id, first, fake::at(kT0));
    EXPECT_EQ(p.closed.size(), 1u);
    EXPECT_EQ(p.lastError(), v1::Error::ERROR_AUTH);
    return lastErrorText(p);
  };
  // A camera that is not in the room and a device that is not paired get the same text,
  // and the text of a wrong key: a stranger learns neither ids nor the room file's path.
  const std::string unknown_camera =
      refusedText(1, authStart("worker", "cam-secret-9", counter, roomcast::kProtocolVersion));
  const std::string unknown_device =
      refusedText(2, authStart("handheld", "phone-zz", counter, roomcast::kProtocolVersion));
  EXPECT_EQ(unknown_camera, unknown_device);
  for (const auto& t : {unknown_camera, unknown_device}) {
    EXPECT_EQ(t.find("cam-secret-9"), std::string::npos) << t;
    EXPECT_EQ(t.find("phone-zz"), std::string::npos) << t;
    EXPECT_EQ(t.find(room.file), std::string::npos) << t;
    EXPECT_EQ(t.find(".yaml"), std::string::npos) << t;
    EXPECT_FALSE(t.empty());
  }
  // A wrong proof after the challenge: the same text.
  FakePeer wrong;
  core.onConnect(3, wrong.link(), "10.0.0.9:5001", fake::at(kT0));
  core.onMessage(3, authStart("handheld", "phone-a", counter, roomcast::kProtocolVersion),
                 fake::at(kT0));
  ASSERT_TRUE(wrong.sent.back().has_auth_challenge());
  v1::Envelope bad;
  bad.mutable_auth_response()->set_role("handheld");
  bad.mutable_auth_response()->set_identity("phone-a");
  bad.mutable_auth_response()->set_mac(std::string(32, 'x'));
  core.onMessage(3, bad, fake::at(kT0));
  EXPECT_EQ(lastErrorText(wrong), unknown_camera);
  // The operator's log has what the peer was not told.
  const std::string logged = log.str();
  EXPECT_NE(logged.find("camera 'cam-secret-9' is not in the room file " + room.file),
            std::string::npos)
      << logged;
  EXPECT_NE(logged.find("handheld 'phone-zz' is not paired"), std::string::npos) << logged;
  EXPECT_NE(logged.find("wrong proof"), std::string::npos) << logged;

  // Without a room secret the worker's hello is its first message: no id or path either.
  EditorCore open(room, {}, {});
  FakePeer stranger;
  open.onConnect(1, stranger.link(), "10.0.0.9:5002", fake::at(kT0));
  open.onMessage(1, fake::workerHello("cam-secret-9"), fake::at(kT0));
  ASSERT_EQ(stranger.closed.size(), 1u);
  const std::string t = lastErrorText(stranger);
  EXPECT_EQ(t.find("cam-secret-9"), std::string::npos) << t;
  EXPECT_EQ(t.find(room.file), std::string::npos) << t;
  EXPECT_NE(log.str().find("camera 'cam-secret-9' is not in the room file " + room.file),
            std::string::npos);
}

TEST(LogSanitising, PeerStringsAreEscapedAndCapped) {
  TempDir dir;
  PairedDevices devices((dir.path / "paired").string());
  ASSERT_EQ(devices.load(), "");
  LogCapture log;
  EditorCore core(fake::classroom(), {}, {}, nullptr, EditorAuth{kSecret, &devices});
  const std::string forged =
      "cam1\n2026-12-22T10:00:00.000 info  [roomcast-editor] Worker ok\x1b[31m";
  const std::string counter(32, 'c');
  FakePeer a, b, c, d;
  core.onConnect(1, a.link(), "10.0.0.9:1", fake::at(kT0));
  core.onMessage(1, authStart("worker", forged, counter, roomcast::kProtocolVersion),
                 fake::at(kT0));
  core.onConnect(2, b.link(), "10.0.0.9:2", fake::at(kT0));
  core.onMessage(2, authStart(forged, "x", counter, roomcast::kProtocolVersion), fake::at(kT0));
  core.onConnect(3, c.link(), "10.0.0.9:3", fake::at(kT0));
  v1::Envelope err;
  err.mutable_error()->set_message(forged + std::string(100'000, 'z'));
  core.onMessage(3, err, fake::at(kT0));
  core.onConnect(4, d.link(), "10.0.0.9:4", fake::at(kT0));
  core.onMessage(
      4, authStart("handheld", std::string(120, 'h') + "\r\n", counter, roomcast::kProtocolVersion),
      fake::at(kT0));
  const std::string logged = log.str();
  // One line per event: four events, four lines, none with a control character.
  std::size_t lines = 0;
  for (char ch : logged) {
    if (ch == '\n') ++lines;
    const auto u = static_cast<unsigned char>(ch);
    EXPECT_FALSE(u < 0x20 && ch != '\n') << "control character " << int(u) << " in " << logged;
  }
  EXPECT_EQ(lines, 4u) << logged;
  EXPECT_NE(logged.find("cam1\\n2026-12-22"), std::string::npos) << logged;
  EXPECT_NE(logged.find("\\x1b[31m"), std::string::npos) << logged;
  EXPECT_LT(logged.size(), 3000u);  // the 100 kB error text is cut
  EXPECT_NE(logged.find("bytes)"), std::string::npos) << logged;
}

TEST(ClockStep, AWallClockStepClosesNoHealthyPeerAndDelaysNoHandshakeTimeout) {
  // The editor's wall clock steps back 60 s (NTP) while the monotonic clock runs on: flood
  // budgets and handshake timeouts are measured on the monotonic clock, so a worker sending at
  // 80 % of its budget is never closed and a silent connection still times out on time.
  auto room = fake::classroom();
  room.editor.max_messages_per_s = 100;
  room.editor.handshake_timeout_s = 5;
  EditorCore core(room, {}, {});
  FakePeer worker, silent;
  std::int64_t mono = 1'000'000, wall = kT0;
  auto at = [&] { return roomcast::editor::EditorTime{wall, mono}; };
  core.onConnect(1, worker.link(), "w", at());
  core.onMessage(1, fake::workerHello("cam1"), at());
  ASSERT_TRUE(worker.closed.empty());
  bool stepped = false;
  for (int i = 0; i < 400; ++i) {  // 80 messages/s for 5 s
    mono += 12'500;
    wall += 12'500;
    if (!stepped && mono >= 3'000'000) {
      wall -= 60'000'000;
      stepped = true;
      core.onConnect(2, silent.link(), "s", at());  // says nothing after the step
    }
    core.onMessage(1, v1::Envelope(), at());  // keep-alives count against the budget too
    if (i % 8 == 0) core.tick(at());
  }
  EXPECT_TRUE(worker.closed.empty()) << worker.closed.front();
  EXPECT_EQ(core.counters().flood_closed, 0u);
  // 3.0 s of the silent peer's 5 s passed; 2.5 s more on the monotonic clock closes it.
  EXPECT_TRUE(silent.closed.empty());
  mono += 2'500'000;
  wall += 2'500'000;
  core.tick(at());
  EXPECT_EQ(silent.closed.size(), 1u);
  EXPECT_EQ(core.counters().handshake_timeouts, 1u);
}

// The worker's side of a session (EditorSession), without sockets: the first message carries
// the protocol version, an editor of another version (or one that sends none) is refused
// naming both versions, and the editor's proof must cover this connection's TLS channel
// binding (a proof relayed from another TLS session is refused).
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/worker/editor_session.hpp"

using namespace roomcast;
using namespace roomcast::worker;

namespace {

const std::string kSecret = "0123456789abcdef-room-secret";

struct Harness {
  std::vector<v1::Envelope> sent;
  std::optional<std::pair<v1::Error::Code, std::string>> failed;
  int configs = 0;
  std::unique_ptr<EditorSession> session;

  explicit Harness(const std::string& secret, const std::string& binding = "") {
    EditorSession::Params p;
    p.editor = "127.0.0.1:7700";
    p.camera_id = "cam1";
    p.secret = secret;
    p.channel_binding = binding;
    EditorSession::Callbacks cb;
    cb.send = [this](const v1::Envelope& e) { sent.push_back(e); };
    cb.fail = [this](v1::Error::Code c, const std::string& m) { failed.emplace(c, m); };
    cb.wall_us = [] { return std::int64_t{1'700'000'000'000'000}; };
    cb.on_config = [this](const v1::WorkerConfig&) { ++configs; };
    session = std::make_unique<EditorSession>(std::move(p), std::move(cb));
    session->begin();
  }

  // The editor's challenge to the first AuthResponse, proven with `key` on `binding`.
  v1::Envelope challenge(const std::string& key, const std::string& binding,
                         std::uint32_t version = kProtocolVersion) const {
    const auto& a = sent.at(0).auth_response();
    v1::Envelope ch;
    const std::string nonce(kAuthNonceBytes, 'n');
    ch.mutable_auth_challenge()->set_nonce(nonce);
    ch.mutable_auth_challenge()->set_mac(
        editorAuthMac(key, a.identity(), a.counter_nonce(), nonce, binding));
    if (version) ch.mutable_auth_challenge()->set_protocol_version(version);
    return ch;
  }
};

}  // namespace

TEST(EditorSession, FirstMessagesCarryTheProtocolVersion) {
  Harness with_secret(kSecret);
  ASSERT_EQ(with_secret.sent.size(), 1u);
  ASSERT_TRUE(with_secret.sent[0].has_auth_response());
  EXPECT_EQ(with_secret.sent[0].auth_response().protocol_version(), kProtocolVersion);
  Harness without(std::string{});
  ASSERT_EQ(without.sent.size(), 1u);
  ASSERT_TRUE(without.sent[0].has_worker_hello());
  EXPECT_EQ(without.sent[0].worker_hello().protocol_version(), kProtocolVersion);
  EXPECT_EQ(without.sent[0].worker_hello().camera_id(), "cam1");
}

TEST(EditorSession, AnEditorOfAnotherVersionIsRefusedNamingBoth) {
  for (std::uint32_t version : {1u, 3u, 0u}) {
    Harness h(kSecret);
    h.session->onMessage(h.challenge(kSecret, "", version));
    ASSERT_TRUE(h.failed) << version;
    EXPECT_EQ(h.failed->first, v1::Error::ERROR_PROTOCOL_VERSION);
    const std::string want = version == 0
                                 ? "the editor sends no protocol version"
                                 : "the editor speaks protocol version " + std::to_string(version);
    EXPECT_NE(h.failed->second.find(want), std::string::npos) << h.failed->second;
    EXPECT_NE(h.failed->second.find("this worker speaks 2"), std::string::npos) << h.failed->second;
    EXPECT_EQ(h.sent.size(), 1u);  // no proof, no hello
    EXPECT_EQ(h.session->phase(), EditorSession::Phase::Failed);
  }
}

TEST(EditorSession, TheEditorsProofMustCoverThisTlsSession) {
  const std::string ours(32, 'A'), theirs(32, 'B');
  {
    // A relay: the editor proved itself on its own TLS session with the relay.
    Harness h(kSecret, ours);
    h.session->onMessage(h.challenge(kSecret, theirs));
    ASSERT_TRUE(h.failed);
    EXPECT_EQ(h.failed->first, v1::Error::ERROR_AUTH);
    EXPECT_NE(h.failed->second.find("on this TLS session"), std::string::npos);
    EXPECT_EQ(h.sent.size(), 1u);  // the worker's proof never leaves
  }
  {
    // The same TLS session end to end: proof, then hello; the worker's proof covers it too.
    Harness h(kSecret, ours);
    h.session->onMessage(h.challenge(kSecret, ours));
    ASSERT_FALSE(h.failed) << h.failed->second;
    ASSERT_EQ(h.sent.size(), 3u);
    const auto& a = h.sent[0].auth_response();
    EXPECT_EQ(h.sent[1].auth_response().mac(),
              clientAuthMac(kSecret, "worker", "cam1", std::string(kAuthNonceBytes, 'n'),
                            a.counter_nonce(), ours));
    EXPECT_TRUE(h.sent[2].has_worker_hello());
    v1::Envelope config;
    config.mutable_worker_config()->set_camera_id("cam1");
    h.session->onMessage(config);
    EXPECT_EQ(h.configs, 1);
    EXPECT_TRUE(h.session->streaming());
  }
  {
    // Plain TCP: no binding on either side, as before.
    Harness h(kSecret);
    h.session->onMessage(h.challenge(kSecret, ""));
    EXPECT_FALSE(h.failed);
  }
}

TEST(EditorSession, NothingIsReadAfterAProtocolError) {
  Harness h(std::string{});
  v1::Envelope hint;
  hint.mutable_reinit_hint()->set_fraction(0.5f);
  h.session->onMessage(hint);  // before WorkerConfig
  ASSERT_TRUE(h.failed);
  EXPECT_EQ(h.failed->first, v1::Error::ERROR_UNEXPECTED);
  v1::Envelope config;
  config.mutable_worker_config()->set_camera_id("cam1");
  h.session->onMessage(config);
  EXPECT_EQ(h.configs, 0);
}

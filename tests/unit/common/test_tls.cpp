// TLS under the framed connections (common/tls.hpp): fingerprints, the self-signed
// certificate, pinning, and plain and TLS peers that must not silently mix.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "roomcast/common/framed_connection.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/tls.hpp"

namespace asio = boost::asio;
namespace fs = std::filesystem;
using roomcast::FramedConnection;
using roomcast::MaybeTlsStream;
namespace v1 = roomcast::v1;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("roomcast-tls-" + std::to_string(::getpid()) + "-" +
                                        std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

v1::Envelope ping(std::uint64_t id) {
  v1::Envelope e;
  e.mutable_clock_ping()->set_id(id);
  return e;
}

// An editor-like loopback server: plain, or TLS through asyncTlsServerAccept.
struct Server {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor{io, {asio::ip::make_address("127.0.0.1"), 0}};
  std::shared_ptr<asio::ssl::context> tls;  // null = plain
  std::vector<std::shared_ptr<FramedConnection>> sessions;
  std::vector<std::string> refused;  // asyncTlsServerAccept errors
  std::vector<std::string> closed;   // FramedConnection close reasons
  std::vector<v1::Envelope> received;

  void acceptOne() {
    acceptor.async_accept([this](boost::system::error_code ec, asio::ip::tcp::socket s) {
      if (ec) return;
      if (!tls) return startSession(MaybeTlsStream(std::move(s)));
      auto stream = std::make_shared<MaybeTlsStream>(std::move(s), *tls);
      v1::Envelope refusal;
      refusal.mutable_error()->set_code(v1::Error::ERROR_TLS_REQUIRED);
      refusal.mutable_error()->set_message("this editor requires TLS");
      roomcast::asyncTlsServerAccept(stream, std::chrono::milliseconds(2000),
                                     roomcast::encodeFrame(refusal),
                                     [this, stream](const std::string& error) {
                                       if (!error.empty()) return refused.push_back(error);
                                       startSession(std::move(*stream));
                                     });
    });
  }
  void startSession(MaybeTlsStream stream) {
    auto c = std::make_shared<FramedConnection>(std::move(stream), FramedConnection::Options{});
    sessions.push_back(c);
    std::weak_ptr<FramedConnection> weak = c;
    c->start(
        [this, weak](const v1::Envelope& e) {
          received.push_back(e);
          if (auto self = weak.lock()) self->send(e);  // echo
        },
        [this](const std::string& why) { closed.push_back(why); });
  }
  template <class Pred>
  void runUntil(Pred done, int max_ms = 3000) {
    for (int i = 0; i < max_ms / 10 && !done(); ++i) {
      io.restart();
      io.run_for(std::chrono::milliseconds(10));
    }
  }
};

// A client handshake on its own socket; result filled on the server's io_context.
struct ClientResult {
  bool done = false, refused = false;
  std::string error, fingerprint;
  std::shared_ptr<MaybeTlsStream> stream;
};

std::shared_ptr<ClientResult> tlsConnect(Server& server, asio::ssl::context& ctx,
                                         const roomcast::TlsClientOptions& options) {
  auto result = std::make_shared<ClientResult>();
  asio::ip::tcp::socket s(server.io);
  s.connect(server.acceptor.local_endpoint());
  result->stream = std::make_shared<MaybeTlsStream>(std::move(s), ctx);
  roomcast::asyncTlsClientHandshake(
      result->stream, "127.0.0.1", options,
      [result](const std::string& e, const std::string& fp, bool refused) {
        result->done = true;
        result->error = e;
        result->fingerprint = fp;
        result->refused = refused;
      });
  return result;
}

struct Certificate {
  TempDir dir;
  std::string cert, key, fingerprint;
  Certificate() {
    cert = (dir.path / "tls" / "editor.crt").string();
    key = (dir.path / "tls" / "editor.key").string();
    EXPECT_TRUE(roomcast::ensureSelfSignedCertificate(cert, key, {"127.0.0.1"}));
    fingerprint = roomcast::certificateFileFingerprint(cert);
  }
};

}  // namespace

TEST(Tls, FingerprintsAreNormalised) {
  const std::string hex(64, 'a');
  EXPECT_EQ(roomcast::normalizeFingerprint(hex), hex);
  std::string colons;
  for (int i = 0; i < 32; ++i) colons += std::string(i ? ":" : "") + "AA";
  EXPECT_EQ(roomcast::normalizeFingerprint(colons), hex);
  EXPECT_EQ(roomcast::normalizeFingerprint(hex.substr(2)), "");        // too short
  EXPECT_EQ(roomcast::normalizeFingerprint(hex.substr(1) + "g"), "");  // not hex
  EXPECT_EQ(roomcast::normalizeFingerprint(""), "");
}

TEST(Tls, SelfSignedCertificateIsMadeOnceWithAPrivateKey) {
  Certificate c;
  struct stat st {};
  ASSERT_EQ(::stat(c.key.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(c.fingerprint.size(), 64u);
  EXPECT_EQ(roomcast::normalizeFingerprint(c.fingerprint), c.fingerprint);
  // Present: kept as is.
  EXPECT_FALSE(roomcast::ensureSelfSignedCertificate(c.cert, c.key, {"127.0.0.1"}));
  EXPECT_EQ(roomcast::certificateFileFingerprint(c.cert), c.fingerprint);
  EXPECT_NO_THROW(roomcast::makeTlsServerContext(c.cert, c.key));
  // A key without its certificate is not replaced silently.
  fs::remove(c.cert);
  EXPECT_THROW(roomcast::ensureSelfSignedCertificate(c.cert, c.key, {"127.0.0.1"}),
               std::runtime_error);
}

TEST(Tls, KeyReadableByOthersIsRefused) {
  Certificate c;
  ::chmod(c.key.c_str(), 0644);
  try {
    roomcast::makeTlsServerContext(c.cert, c.key);
    FAIL() << "a world-readable key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(c.key), std::string::npos) << e.what();
  }
}

TEST(Tls, PinnedFingerprintConnectsAndCarriesFrames) {
  Certificate c;
  Server server;
  server.tls = roomcast::makeTlsServerContext(c.cert, c.key);
  server.acceptOne();
  auto ctx = roomcast::makeTlsClientContext();
  auto r = tlsConnect(server, *ctx, {true, c.fingerprint});
  server.runUntil([&] { return r->done && !server.sessions.empty(); });
  ASSERT_TRUE(r->done);
  ASSERT_EQ(r->error, "");
  EXPECT_EQ(r->fingerprint, c.fingerprint);
  auto client =
      std::make_shared<FramedConnection>(std::move(*r->stream), FramedConnection::Options{});
  EXPECT_TRUE(client->isTls());
  std::vector<v1::Envelope> echoed;
  client->start([&](const v1::Envelope& e) { echoed.push_back(e); }, [](const std::string&) {});
  for (int i = 0; i < 20; ++i) client->send(ping(i));
  server.runUntil([&] { return echoed.size() >= 20; });
  ASSERT_EQ(echoed.size(), 20u);
  EXPECT_EQ(echoed[19].clock_ping().id(), 19u);
}

TEST(Tls, WrongPinIsRefusedWithBothFingerprints) {
  Certificate c;
  Server server;
  server.tls = roomcast::makeTlsServerContext(c.cert, c.key);
  server.acceptOne();
  auto ctx = roomcast::makeTlsClientContext();
  const std::string wrong(64, '0');
  auto r = tlsConnect(server, *ctx, {true, wrong});
  server.runUntil([&] { return r->done && !server.refused.empty(); });
  ASSERT_TRUE(r->done);
  EXPECT_NE(r->error.find("not the pinned " + wrong), std::string::npos) << r->error;
  EXPECT_NE(r->error.find(c.fingerprint), std::string::npos) << r->error;
  EXPECT_EQ(r->error.find('\n'), std::string::npos);  // one line
  EXPECT_TRUE(r->refused);                            // the same editor fails the pin again
  EXPECT_TRUE(server.sessions.empty());
}

TEST(Tls, WithoutPinASelfSignedCertificateIsNotTrusted) {
  Certificate c;
  Server server;
  server.tls = roomcast::makeTlsServerContext(c.cert, c.key);
  server.acceptOne();
  auto ctx = roomcast::makeTlsClientContext();
  auto r = tlsConnect(server, *ctx, {true, ""});
  server.runUntil([&] { return r->done; });
  ASSERT_TRUE(r->done);
  EXPECT_NE(r->error.find("not trusted by this host's CA store"), std::string::npos) << r->error;
  EXPECT_NE(r->error.find("--tls-fingerprint " + c.fingerprint), std::string::npos) << r->error;
  EXPECT_TRUE(r->refused);
}

TEST(Tls, PlainClientOfATlsServerGetsAPlainErrorAndOthersGoOn) {
  Certificate c;
  Server server;
  server.tls = roomcast::makeTlsServerContext(c.cert, c.key);
  server.acceptOne();
  // A TLS session first, then a plain client.
  auto ctx = roomcast::makeTlsClientContext();
  auto r = tlsConnect(server, *ctx, {true, c.fingerprint});
  server.runUntil([&] { return r->done && !server.sessions.empty(); });
  ASSERT_EQ(r->error, "");
  auto good =
      std::make_shared<FramedConnection>(std::move(*r->stream), FramedConnection::Options{});
  std::vector<v1::Envelope> echoed;
  good->start([&](const v1::Envelope& e) { echoed.push_back(e); }, [](const std::string&) {});

  server.acceptOne();
  asio::ip::tcp::socket s(server.io);
  s.connect(server.acceptor.local_endpoint());
  auto plain = std::make_shared<FramedConnection>(std::move(s), FramedConnection::Options{});
  std::vector<v1::Envelope> plain_got;
  std::string plain_closed;
  plain->start([&](const v1::Envelope& e) { plain_got.push_back(e); },
               [&](const std::string& why) { plain_closed = why; });
  plain->send(ping(1));
  server.runUntil([&] { return !server.refused.empty() && !plain_closed.empty(); });
  ASSERT_EQ(server.refused.size(), 1u);
  EXPECT_NE(server.refused[0].find("plain (non-TLS) client"), std::string::npos)
      << server.refused[0];
  ASSERT_EQ(plain_got.size(), 1u);
  EXPECT_EQ(plain_got[0].error().code(), v1::Error::ERROR_TLS_REQUIRED);

  good->send(ping(7));
  server.runUntil([&] { return !echoed.empty(); });
  ASSERT_EQ(echoed.size(), 1u);
  EXPECT_EQ(echoed[0].clock_ping().id(), 7u);
  EXPECT_TRUE(server.sessions[0]->isOpen());
}

TEST(Tls, TlsClientOfAPlainServerIsClosedWithAReasonOnBothSides) {
  Certificate c;
  Server server;  // plain
  server.acceptOne();
  auto ctx = roomcast::makeTlsClientContext();
  auto r = tlsConnect(server, *ctx, {true, c.fingerprint});
  server.runUntil([&] { return r->done && !server.closed.empty(); });
  ASSERT_TRUE(r->done);
  EXPECT_NE(r->error.find("is it a plain editor?"), std::string::npos) << r->error;
  EXPECT_FALSE(r->refused);  // no certificate was seen: an editor being reconfigured may cure it
  ASSERT_EQ(server.closed.size(), 1u);
  EXPECT_NE(server.closed[0].find("speaks TLS on a plain connection"), std::string::npos)
      << server.closed[0];
  EXPECT_TRUE(server.received.empty());
}

// editor.tls in the room file: paths resolved, errors named by file, line and key.
TEST(Tls, RoomFileKeys) {
  const std::string base = "cameras:\n  - id: cam1\neditor:\n  tls:\n";
  auto cfg = roomcast::parseRoomConfig(
      base + "    cert_file: tls/e.crt\n    key_file: tls/e.key\n    http: false\n", "room.yaml",
      "/etc/roomcast");
  EXPECT_EQ(cfg.editor.tls_cert_file, "/etc/roomcast/tls/e.crt");
  EXPECT_EQ(cfg.editor.tls_key_file, "/etc/roomcast/tls/e.key");
  EXPECT_FALSE(cfg.editor.tls_http);
  EXPECT_TRUE(cfg.editor.tls_create);
  EXPECT_EQ(roomcast::parseRoomConfig("cameras:\n  - id: cam1\n", "room.yaml", "/etc")
                .editor.tls_cert_file,
            "");
  auto errorOf = [](const std::string& text) -> std::string {
    try {
      roomcast::parseRoomConfig(text, "room.yaml", "/etc/roomcast");
    } catch (const roomcast::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(errorOf(base + "    cert_file: e.crt\n"),
            "room.yaml:5: editor.tls.key_file: required key is missing");
  EXPECT_EQ(errorOf(base + "    cert_file: e.crt\n    key_file: e.key\n    htps: true\n"),
            "room.yaml:7: editor.tls.htps: unknown key");
  EXPECT_NE(errorOf(base + "    cert_file: e.pem\n    key_file: e.pem\n")
                .find("editor.tls.key_file: must differ"),
            std::string::npos);
}

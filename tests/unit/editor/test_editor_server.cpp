// The editor's accept loop and the limits before authentication (server.hpp): connections
// waiting to authenticate capped in total and per address, 64 KiB per message until the hello
// is served, the handshake timeout counted from accept (TLS included), failed accepts backed
// off. A real Server on loopback, its io_context on a thread of its own; the tests speak the
// wire with plain sockets and give the core a clock of their own.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "fake_peer.hpp"
#include "roomcast/common/framing.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/editor/server.hpp"

namespace asio = boost::asio;
namespace v1 = roomcast::v1;
using roomcast::editor::EditorCore;
using roomcast::editor::EditorTime;
using roomcast::editor::Server;

namespace {

// Waits (polling) until `done()` or a generous deadline; the result says which.
template <class F>
bool eventually(F done, std::chrono::milliseconds limit = std::chrono::seconds(5)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

struct Editor {
  roomcast::RoomConfig room = fake::classroom();
  EditorCore core{room, {}, {}};
  asio::io_context io;
  std::atomic<std::int64_t> now_us{1'700'000'000'000'000};
  std::optional<Server> server;
  std::thread thread;

  explicit Editor(Server::Options options) {
    options.host = "127.0.0.1";
    options.port = 0;
    options.idle_timeout_s = 60;  // the tests' peers are silent on purpose
    options.clock = [this] { return fake::at(now_us.load()); };
    server.emplace(io, core, options);
    EXPECT_FALSE(server->listen());
    server->start();
    // Returns once the io thread runs handlers, before a test takes every descriptor away.
    std::promise<void> running;
    asio::post(io, [&running] { running.set_value(); });
    thread = std::thread([this] {
      auto guard = asio::make_work_guard(io);
      io.run();
    });
    running.get_future().wait();
  }
  ~Editor() {
    server->stop();
    eventually([this] { return server->sessions() == 0; }, std::chrono::seconds(2));
    io.stop();
    thread.join();
  }
  std::size_t pending() const { return server->connectionStats().limit.pending; }
};

// A blocking client socket from `source` (127.0.0.x), connected to the editor.
int connectFrom(const std::string& source, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::inet_pton(AF_INET, source.c_str(), &local.sin_addr);
  EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local), 0);
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(port);
  ::inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&remote), sizeof remote), 0);
  return fd;
}

void sendAll(int fd, const std::string& bytes) {
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    ASSERT_GT(n, 0);
    off += static_cast<std::size_t>(n);
  }
}

// The next envelope from the editor; nullopt at end of stream (or after 5 s without one).
std::optional<v1::Envelope> readEnvelope(int fd, roomcast::FrameDecoder& decoder) {
  for (;;) {
    v1::Envelope e;
    if (decoder.next(e) == roomcast::FrameDecoder::Status::Message) return e;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return std::nullopt;
    char buf[65536];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return std::nullopt;
    if (!decoder.feed(std::string_view(buf, static_cast<std::size_t>(n)))) return std::nullopt;
  }
}

// True when the editor closed `fd` without sending anything first.
bool closedAtOnce(int fd) {
  roomcast::FrameDecoder decoder;
  return !readEnvelope(fd, decoder).has_value() && decoder.framesDecoded() == 0;
}

}  // namespace

TEST(EditorServer, UnauthenticatedConnectionsAreCappedPerAddressAndInTotal) {
  Server::Options o;
  o.max_unauthenticated = 3;
  o.max_unauthenticated_per_address = 2;
  Editor ed(o);
  const auto port = ed.server->port();
  const int a1 = connectFrom("127.0.0.1", port), a2 = connectFrom("127.0.0.1", port);
  ASSERT_TRUE(eventually([&] { return ed.pending() == 2; }));
  const int a3 = connectFrom("127.0.0.1", port);  // a third from one address
  EXPECT_TRUE(closedAtOnce(a3));
  const int b1 = connectFrom("127.0.0.2", port);
  ASSERT_TRUE(eventually([&] { return ed.pending() == 3; }));
  const int c1 = connectFrom("127.0.0.3", port);  // a fourth in all
  EXPECT_TRUE(closedAtOnce(c1));
  auto st = ed.server->connectionStats().limit;
  EXPECT_EQ(st.refused_per_address, 1u);
  EXPECT_EQ(st.refused_total, 1u);
  // A worker that says its hello leaves the count: another address gets in.
  sendAll(a1, roomcast::encodeFrame(fake::workerHello("cam1")));
  roomcast::FrameDecoder d1(64u << 20);
  const auto config = readEnvelope(a1, d1);
  ASSERT_TRUE(config.has_value());
  EXPECT_TRUE(config->has_worker_config());
  ASSERT_TRUE(eventually([&] { return ed.pending() == 2; }));
  const int c2 = connectFrom("127.0.0.3", port);
  ASSERT_TRUE(eventually([&] { return ed.pending() == 3; }));
  EXPECT_EQ(ed.server->connectionStats().limit.refused_total, 1u);
  // Closing gives the slot back too.
  ::close(b1);
  ASSERT_TRUE(eventually([&] { return ed.pending() == 2; }));
  for (int fd : {a1, a2, a3, c1, c2}) ::close(fd);
}

TEST(EditorServer, MessagesBeforeTheHelloAreAtMost64KiB) {
  Editor ed(Server::Options{});
  const auto port = ed.server->port();
  v1::Envelope big;
  big.mutable_frame()->set_camera_id("cam1");
  big.mutable_frame()->set_jpeg(std::string(100 * 1024, 'j'));
  // Before the hello: refused at its header, with the reason, and closed.
  const int stranger = connectFrom("127.0.0.1", port);
  sendAll(stranger, roomcast::encodeFrame(big).substr(0, 4));
  roomcast::FrameDecoder ds;
  const auto error = readEnvelope(stranger, ds);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->error().code(), v1::Error::ERROR_FRAME_TOO_LARGE);
  EXPECT_EQ(error->error().message(), "frame longer than 65536 bytes");
  EXPECT_FALSE(readEnvelope(stranger, ds).has_value());  // closed
  // After the hello, up to editor.max_message_bytes: the connection goes on (ping, pong).
  const int worker = connectFrom("127.0.0.1", port);
  sendAll(worker, roomcast::encodeFrame(fake::workerHello("cam1")));
  roomcast::FrameDecoder dw(64u << 20);
  const auto config = readEnvelope(worker, dw);
  ASSERT_TRUE(config.has_value());
  ASSERT_TRUE(config->has_worker_config());
  v1::Envelope ping;
  ping.mutable_clock_ping()->set_id(7);
  sendAll(worker, roomcast::encodeFrame(big) + roomcast::encodeFrame(ping));
  std::optional<v1::Envelope> e;
  do {
    e = readEnvelope(worker, dw);
  } while (e && !e->has_clock_pong() && !e->has_error());
  ASSERT_TRUE(e.has_value());
  EXPECT_FALSE(e->has_error()) << e->error().message();
  EXPECT_EQ(e->clock_pong().id(), 7u);
  ::close(stranger);
  ::close(worker);
}

TEST(EditorServer, HandshakeTimeoutCountsFromAcceptNotFromTheEndOfTls) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("roomcast-server-" + std::to_string(::getpid()));
  const std::string cert = (dir / "editor.crt").string(), key = (dir / "editor.key").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(roomcast::ensureSelfSignedCertificate(cert, key, {"127.0.0.1"}));
  Server::Options o;
  o.tls = roomcast::makeTlsServerContext(cert, key);
  o.handshake_timeout_s = 5;  // the core's (room: editor.handshake_timeout_s)
  Editor ed(o);
  ASSERT_DOUBLE_EQ(ed.room.editor.handshake_timeout_s, 5.0);
  asio::io_context cio;
  asio::ssl::context cctx(asio::ssl::context::tls_client);
  cctx.set_verify_mode(asio::ssl::verify_none);
  asio::ssl::stream<asio::ip::tcp::socket> client(cio, cctx);
  client.next_layer().connect({asio::ip::make_address("127.0.0.1"), ed.server->port()});
  ASSERT_TRUE(eventually([&] { return ed.pending() == 1; }));  // accepted: the clock starts
  ed.now_us += 4'000'000;  // the TLS handshake takes 4 s (by the editor's clock)
  client.handshake(asio::ssl::stream_base::client);
  ASSERT_TRUE(eventually([&] { return ed.server->sessions() == 1; }));
  ed.now_us += 2'000'000;  // 6 s after accept, 2 s after TLS, no hello
  EXPECT_TRUE(eventually([&] { return ed.core.counters().handshake_timeouts == 1; }))
      << "the handshake timeout started after the TLS handshake";
  std::filesystem::remove_all(dir);
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROOMCAST_SANITIZED 1
#endif
#endif

TEST(EditorServer, FailedAcceptsBackOffInsteadOfSpinning) {
#ifdef ROOMCAST_SANITIZED
  // UBSan's type checks open a pipe on a cache miss and report a false "not an object" when
  // the process has no descriptor left, which is what this test arranges.
  GTEST_SKIP() << "needs a process without descriptors, where the sanitizers' checks fail";
#endif
  Editor ed(Server::Options{});
  // The client's socket first: then the process runs out of descriptors, so the editor's
  // accept fails with EMFILE while the connection waits in the backlog.
  const int client = ::socket(AF_INET, SOCK_STREAM, 0);
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &old), 0);
  std::size_t open_now = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) {
    (void)e;
    ++open_now;
  }
  rlimit low = old;
  low.rlim_cur = open_now + 16;
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
  std::vector<int> filler;
  for (int fd; (fd = ::open("/dev/null", O_RDONLY)) >= 0;) filler.push_back(fd);
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(ed.server->port());
  ::inet_pton(AF_INET, "127.0.0.1", &remote.sin_addr);
  ASSERT_EQ(::connect(client, reinterpret_cast<sockaddr*>(&remote), sizeof remote), 0);
  ASSERT_TRUE(eventually([&] { return ed.server->connectionStats().accept_errors > 0; }));
  // However fast the machine: 10 ms doubling is at most 6 tries in the next 0.3 s (re-arming
  // at once made thousands).
  const auto before = ed.server->connectionStats().accept_errors;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto during = ed.server->connectionStats();
  for (int fd : filler) ::close(fd);
  ::setrlimit(RLIMIT_NOFILE, &old);
  EXPECT_LE(during.accept_errors - before, 6u);
  EXPECT_EQ(during.accept_backoffs, 1u);
  // Descriptors again: the waiting connection is accepted (within the 1 s maximum delay).
  EXPECT_TRUE(eventually([&] { return ed.pending() == 1; }));
  EXPECT_EQ(ed.server->connectionStats().accept_backoffs, 1u);
  ::close(client);
}

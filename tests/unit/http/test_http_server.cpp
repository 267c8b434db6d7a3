// The HTTP output over real loopback sockets: requests, keep-alive, MJPEG parts as a
// client parses them, viewer counts, slow viewers that skip frames without holding memory.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "roomcast/http/http_server.hpp"

using namespace roomcast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// Waits (bounded) for a condition that another thread makes true.
bool eventually(const std::function<bool()>& condition) {
  for (int i = 0; i < 1000; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

struct Client {
  explicit Client(int port) : socket(io) {
    socket.connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  }
  void send(const std::string& request) { net::write(socket, net::buffer(request)); }
  // Reads up to and including "\r\n\r\n"; returns the head.
  std::string readHead() {
    const std::size_t n = net::read_until(socket, buffer, "\r\n\r\n");
    std::string head(static_cast<const char*>(buffer.data().data()), n);
    buffer.consume(n);
    return head;
  }
  std::string readBytes(std::size_t count) {
    if (buffer.size() < count)
      net::read(socket, buffer, net::transfer_exactly(count - buffer.size()));
    std::string out(static_cast<const char*>(buffer.data().data()), count);
    buffer.consume(count);
    return out;
  }
  static std::size_t contentLength(const std::string& head) {
    const auto pos = head.find("Content-Length: ");
    return pos == std::string::npos ? 0 : std::stoul(head.substr(pos + 16));
  }
  std::pair<std::string, std::string> get(const std::string& target) {
    send("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    std::string head = readHead();
    return {head, readBytes(contentLength(head))};
  }
  net::io_context io;
  tcp::socket socket;
  net::streambuf buffer;
};

struct HttpServerTest : ::testing::Test {
  void SetUp() override {
    HttpServer::Options options;
    options.port = 0;
    options.max_viewers = 60;
    options.handler.camera_ids = {"cam1"};
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json{{"on_air", "cam1"}}; };
    callbacks.operator_request = [this](const std::string& body, const std::string& who) {
      std::lock_guard lock(operator_mutex);  // called on the server's thread
      operator_calls.emplace_back(body, who);
      return HttpCallbacks::ApiReply{409, {{"error", "cam1 is offline"}}};
    };
    server = std::make_unique<HttpServer>(options, hub, callbacks);
    ASSERT_FALSE(server->start());
    port = server->port();
    ASSERT_GT(port, 0);
  }
  void TearDown() override { server->stop(); }
  FrameHub hub;
  std::unique_ptr<HttpServer> server;
  int port = 0;
  std::mutex operator_mutex;
  std::vector<std::pair<std::string, std::string>> operator_calls;  // body, who
};

}  // namespace

TEST_F(HttpServerTest, AnswersRequestsOnOneKeptAliveConnection) {
  Client c(port);
  auto [head, body] = c.get("/api/state");
  EXPECT_EQ(head.rfind("HTTP/1.1 200 OK\r\n", 0), 0u);
  EXPECT_EQ(nlohmann::json::parse(body)["on_air"], "cam1");
  auto [head2, body2] = c.get("/does/not/exist");
  EXPECT_EQ(head2.rfind("HTTP/1.1 404", 0), 0u);
  c.send("POST /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 2\r\n\r\nhi");
  auto head3 = c.readHead();
  EXPECT_EQ(head3.rfind("HTTP/1.1 405", 0), 0u);
  c.readBytes(Client::contentLength(head3));
  auto [head4, body4] = c.get("/metrics");
  EXPECT_NE(body4.find("roomcast_http_requests_total{code=\"404\"} 1"), std::string::npos);
}

// The request's body and the client's address reach the editor; its answer comes back.
TEST_F(HttpServerTest, AnOperatorPostCarriesItsBodyAndWhoSentIt) {
  Client c(port);
  const std::string body = R"({"mode":"pin","camera":"cam1"})";
  c.send(
      "POST /api/operator HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Requested-With: roomcast\r\n"
      "Content-Type: application/json\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n" + body);
  const std::string head = c.readHead();
  EXPECT_EQ(head.rfind("HTTP/1.1 409 Conflict\r\n", 0), 0u) << head;
  EXPECT_EQ(nlohmann::json::parse(c.readBytes(Client::contentLength(head)))["error"],
            "cam1 is offline");
  std::lock_guard lock(operator_mutex);
  ASSERT_EQ(operator_calls.size(), 1u);
  EXPECT_EQ(operator_calls[0].first, body);
  EXPECT_EQ(operator_calls[0].second.rfind("127.0.0.1:", 0), 0u) << operator_calls[0].second;
  EXPECT_NE(operator_calls[0].second.find("(loopback, no token configured)"), std::string::npos);
}

TEST_F(HttpServerTest, StreamsMjpegPartsAndCountsTheViewer) {
  Client c(port);
  c.send("GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  const std::string head = c.readHead();
  EXPECT_NE(head.find("Content-Type: multipart/x-mixed-replace;boundary=roomcastframe"),
            std::string::npos);
  ASSERT_TRUE(eventually([&] { return hub.consumers("programme") == 1; }));
  EXPECT_EQ(server->stats()->viewers(), 1);
  for (int i = 0; i < 3; ++i) {
    const std::string jpeg = "\xFF\xD8 frame " + std::to_string(i) + " \xFF\xD9";
    hub.publish("programme", std::make_shared<const std::string>(jpeg), 1000 + i);
    const std::string part = c.readHead();
    EXPECT_EQ(part.rfind("--roomcastframe\r\nContent-Type: image/jpeg\r\n", 0), 0u);
    EXPECT_EQ(Client::contentLength(part), jpeg.size());
    EXPECT_EQ(c.readBytes(jpeg.size()), jpeg);
    EXPECT_EQ(c.readBytes(2), "\r\n");
  }
  c.socket.close();  // the viewer hangs up: its place and the subscription go at once
  EXPECT_TRUE(eventually([&] { return hub.consumers("programme") == 0; }));
  EXPECT_TRUE(eventually([&] { return server->stats()->viewers() == 0; }));
}

TEST_F(HttpServerTest, SnapshotWaitsForTheNextFrameWhenNoneIsFresh) {
  Client c(port);
  c.send("GET /snapshot.jpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return hub.consumers("programme") == 1; }));
  hub.publish("programme", std::make_shared<const std::string>("\xFF\xD8snap\xFF\xD9"), 1);
  const std::string head = c.readHead();
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(head.find("Content-Type: image/jpeg"), std::string::npos);
  EXPECT_EQ(c.readBytes(Client::contentLength(head)), "\xFF\xD8snap\xFF\xD9");
  EXPECT_TRUE(eventually([&] { return hub.consumers("programme") == 0; }));
}

TEST_F(HttpServerTest, SlowViewersSkipFramesAndHoldNoBacklog) {
  // 20 viewers that never read, one that does. 300 frames of 200 kB = 60 MB published:
  // socket buffers fill, then each stalled viewer holds one frame in flight and the
  // freshest one waiting, and the reading viewer keeps up.
  std::vector<std::unique_ptr<Client>> stalled;
  for (int i = 0; i < 20; ++i) {
    stalled.push_back(std::make_unique<Client>(port));
    stalled.back()->send("GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  }
  Client reader(port);
  reader.send("GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  reader.readHead();
  ASSERT_TRUE(eventually([&] { return hub.consumers("programme") == 21; }));
  std::vector<std::weak_ptr<const std::string>> published;
  for (int i = 0; i < 300; ++i) {
    auto jpeg = std::make_shared<const std::string>(200000, static_cast<char>(i));
    published.push_back(jpeg);
    hub.publish("programme", jpeg, i);
    const std::string part = reader.readHead();
    reader.readBytes(Client::contentLength(part) + 2);
  }
  // Frames still referenced: the hub's latest, plus at most two per viewer.
  std::size_t alive = 0;
  for (const auto& w : published) alive += w.expired() ? 0 : 1;
  EXPECT_LE(alive, 1u + 2u * 21u);
  const auto counters = server->stats()->streamCounters();
  EXPECT_GT(counters.at("programme").skipped, 1000u);
  EXPECT_EQ(server->stats()->viewers(), 21);
}

TEST_F(HttpServerTest, StopClosesEveryViewer) {
  Client c(port);
  c.send("GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  c.readHead();
  ASSERT_TRUE(eventually([&] { return hub.consumers("programme") == 1; }));
  server->stop();
  EXPECT_EQ(hub.consumers("programme"), 0);
  boost::system::error_code ec;
  char byte;
  c.socket.read_some(net::buffer(&byte, 1), ec);
  EXPECT_TRUE(ec);  // closed by the server
}

// ---- Before authentication: 401 closes, the header timeout, the caps ----------------------

namespace {

// True when the server closes `socket` (EOF or reset) within `limit`; the bytes it sent
// before are read and dropped.
bool closedByServer(tcp::socket& socket, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  socket.non_blocking(true);
  char bytes[4096];
  while (std::chrono::steady_clock::now() < deadline) {
    boost::system::error_code ec;
    socket.read_some(net::buffer(bytes), ec);
    if (ec == net::error::would_block) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (ec) return true;  // eof, reset
  }
  return false;
}

// A client connecting from `source` (any address of 127.0.0.0/8 is this host's loopback).
std::unique_ptr<tcp::socket> connectFrom(net::io_context& io, const std::string& source, int port) {
  auto socket = std::make_unique<tcp::socket>(io);
  socket->open(tcp::v4());
  socket->bind(tcp::endpoint(net::ip::make_address(source), 0));
  socket->connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  return socket;
}

struct GuardedServerTest : ::testing::Test {
  void start(double header_timeout_s, int max_unauthenticated, int per_address) {
    HttpServer::Options options;
    options.port = 0;
    options.handler.token = "s3cret-token";
    options.header_timeout_s = header_timeout_s;
    options.max_unauthenticated = max_unauthenticated;
    options.max_unauthenticated_per_address = per_address;
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json{{"on_air", "cam1"}}; };
    server = std::make_unique<HttpServer>(options, hub, callbacks);
    ASSERT_FALSE(server->start());
    port = server->port();
  }
  void TearDown() override {
    if (server) server->stop();
  }
  FrameHub hub;
  std::unique_ptr<HttpServer> server;
  int port = 0;
  net::io_context io;
};

}  // namespace

TEST_F(GuardedServerTest, AnUnauthorizedRequestIsAnsweredAndTheConnectionClosed) {
  start(10.0, 32, 8);
  Client c(port);
  c.send("GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");  // keep-alive asked
  const std::string head = c.readHead();
  EXPECT_EQ(head.rfind("HTTP/1.1 401", 0), 0u) << head;
  EXPECT_NE(head.find("Connection: close\r\n"), std::string::npos) << head;
  c.readBytes(Client::contentLength(head));
  EXPECT_TRUE(closedByServer(c.socket, std::chrono::seconds(5)));
  // With the token the connection is kept.
  Client ok(port);
  auto [head2, body2] = ok.get("/api/state?token=s3cret-token");
  EXPECT_NE(head2.find("Connection: keep-alive"), std::string::npos) << head2;
  auto [head3, body3] = ok.get("/api/state?token=s3cret-token");
  EXPECT_EQ(head3.rfind("HTTP/1.1 200", 0), 0u) << head3;
}

// A slowloris trickles a header byte by byte: the deadline runs from accept, not per byte.
TEST_F(GuardedServerTest, AHeaderStillIncompleteAtTheTimeoutFromAcceptIsClosed) {
  start(0.3, 32, 8);
  Client slow(port);
  const std::string header = "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: aaaaaaaa";
  bool closed = false;
  // One byte each 50 ms for at most 5 s (16 times the timeout): without the deadline from
  // accept the idle timeout (30 s) would keep it open all along.
  for (int i = 0; i < 100 && !closed; ++i) {
    boost::system::error_code ec;
    net::write(slow.socket, net::buffer(&header[i % header.size()], 1), ec);
    closed = ec || closedByServer(slow.socket, std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(closed);
  EXPECT_TRUE(eventually([&] { return server->stats()->headerTimeouts() == 1; }));
  EXPECT_TRUE(eventually([&] { return server->stats()->unauthenticatedConnections() == 0; }));
  // An authenticated keep-alive connection is past that deadline: idle, it stays open.
  Client ok(port);
  ok.get("/api/state?token=s3cret-token");
  EXPECT_FALSE(closedByServer(ok.socket, std::chrono::milliseconds(900)));
  ok.socket.non_blocking(false);
  auto [head, body] = ok.get("/api/state?token=s3cret-token");
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u) << head;
}

TEST_F(GuardedServerTest, TheCapsCloseTheOldestUnauthenticatedConnectionToMakeRoom) {
  start(30.0, 4, 2);
  std::vector<std::unique_ptr<tcp::socket>> a, b;
  const auto accepted = [&](int n) {
    return eventually([&] { return server->stats()->connections() == n; });
  };
  a.push_back(connectFrom(io, "127.0.0.2", port));
  a.push_back(connectFrom(io, "127.0.0.2", port));
  ASSERT_TRUE(accepted(2));
  // A third from the same address: that address's oldest makes room.
  a.push_back(connectFrom(io, "127.0.0.2", port));
  EXPECT_TRUE(closedByServer(*a[0], std::chrono::seconds(5)));
  EXPECT_FALSE(closedByServer(*a[1], std::chrono::milliseconds(50)));
  b.push_back(connectFrom(io, "127.0.0.3", port));
  b.push_back(connectFrom(io, "127.0.0.3", port));
  ASSERT_TRUE(accepted(4));
  EXPECT_EQ(server->stats()->unauthenticatedConnections(), 4);
  // The total is reached: a newcomer from a third address pushes out the oldest of the
  // addresses that hold the most (a[1], older than b[0]).
  Client newcomer(port);  // from 127.0.0.1
  EXPECT_TRUE(closedByServer(*a[1], std::chrono::seconds(5)));
  for (auto* s : {a[2].get(), b[0].get(), b[1].get()})
    EXPECT_FALSE(closedByServer(*s, std::chrono::milliseconds(50)));
  newcomer.socket.non_blocking(false);
  auto [head, body] = newcomer.get("/api/state?token=s3cret-token");
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u) << head;
  EXPECT_EQ(server->stats()->unauthenticatedEvicted(), 2u);
  // Authenticated, the newcomer left the pool: 3 remain.
  EXPECT_TRUE(eventually([&] { return server->stats()->unauthenticatedConnections() == 3; }));
  const std::string metrics = server->handler().metricsText();
  EXPECT_NE(metrics.find("roomcast_http_unauthenticated_closed_total{reason=\"cap\"} 2"),
            std::string::npos);
}

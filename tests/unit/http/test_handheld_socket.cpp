// The phone page's routes on the HTTP port (/handheld, its files, the WebSocket /handheld/ws)
// over real loopback sockets, with Beast's WebSocket client: the page is public where every
// other route wants the token; a binary message reaches the editor's handler byte for byte
// and the handler's messages come back; a foreign Origin, a text message, an oversized
// message, too many sessions and a plain GET are refused and counted.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <unistd.h>

#include <filesystem>

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>

#include "roomcast/common/tls.hpp"
#include "roomcast/http/handheld_page.hpp"
#include "roomcast/http/http_server.hpp"

using namespace roomcast::http;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = boost::beast::websocket;
using tcp = net::ip::tcp;

namespace {

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

bool eventually(const std::function<bool()>& condition) {
  for (int i = 0; i < 500; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

struct WsClient {
  WsClient() : ws(io) {}
  // The upgrade's status (101 when accepted).
  unsigned connect(int port, const std::string& origin) {
    ws.next_layer().connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      if (!origin.empty()) req.set(beast::http::field::origin, origin);
    }));
    websocket::response_type res;
    beast::error_code ec;
    ws.handshake(res, "127.0.0.1:" + std::to_string(port), "/handheld/ws", ec);
    error = ec;
    return res.result_int();
  }
  net::io_context io;
  websocket::stream<tcp::socket> ws;
  beast::error_code error;
};

struct HandheldSocketTest : ::testing::Test {
  void SetUp() override {
    HttpServer::Options options;
    options.port = 0;
    options.handler.token = kToken;  // every other route wants it
    options.max_websockets_per_address = 2;
    options.websocket_max_message_bytes = 1024;
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json::object(); };
    callbacks.handheld_socket = [this](WebSocketLink link, const std::string& peer) {
      std::lock_guard lock(mutex);
      peers.push_back(peer);
      auto shared = std::make_shared<WebSocketLink>(std::move(link));
      WebSocketHandler h;
      h.on_message = [this, shared](const std::string& message) {
        {
          std::lock_guard lock(mutex);
          messages.push_back(message);
        }
        shared->send("echo:" + message);
      };
      h.on_close = [this](const std::string& reason) {
        std::lock_guard lock(mutex);
        closes.push_back(reason);
      };
      return h;
    };
    server = std::make_unique<HttpServer>(options, hub, callbacks);
    ASSERT_FALSE(server->start());
    port = server->port();
  }
  void TearDown() override { server->stop(); }
  std::string origin() const { return "http://127.0.0.1:" + std::to_string(port); }
  std::size_t closeCount() {
    std::lock_guard lock(mutex);
    return closes.size();
  }
  std::uint64_t refused(const std::string& reason) {
    const auto r = server->stats()->webSocketRefused();
    const auto it = r.find(reason);
    return it == r.end() ? 0 : it->second;
  }
  // The status of an upgrade request for /handheld/ws with `origin`, sent by hand (Beast's
  // client reports a declined handshake without the response's status).
  int upgradeStatus(const std::string& origin) {
    net::io_context io;
    tcp::socket s(io);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    const std::string req =
        "GET /handheld/ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: "
        "Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: "
        "13\r\nOrigin: " +
        origin + "\r\n\r\n";
    net::write(s, net::buffer(req));
    beast::flat_buffer buf;
    beast::http::response<beast::http::string_body> res;
    beast::error_code ec;
    beast::http::read(s, buf, res, ec);
    return res.result_int();
  }
  // One plain HTTP/1.1 request; the response's head and body.
  std::string get(const std::string& target) {
    net::io_context io;
    tcp::socket s(io);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    const std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    net::write(s, net::buffer(req));
    beast::flat_buffer buf;
    beast::http::response<beast::http::string_body> res;
    beast::error_code ec;
    beast::http::read(s, buf, res, ec);
    last_type = std::string(res[beast::http::field::content_type]);
    return std::to_string(res.result_int()) + " " + res.body();
  }
  FrameHub hub;
  std::unique_ptr<HttpServer> server;
  int port = 0;
  std::mutex mutex;
  std::vector<std::string> peers, messages, closes;
  std::string last_type;
};

}  // namespace

TEST_F(HandheldSocketTest, ThePageIsServedWithoutTheTokenAndTheRestStillWantsIt) {
  const std::string page = get("/handheld");
  EXPECT_EQ(page.rfind("200 ", 0), 0u) << page.substr(0, 80);
  EXPECT_NE(page.find("handheld.js"), std::string::npos);
  EXPECT_EQ(get("/handheld/envelope.js").rfind("200 ", 0), 0u);
  EXPECT_EQ(last_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(get("/handheld/nothing.js").rfind("404 ", 0), 0u);
  EXPECT_EQ(get("/api/state").rfind("401 ", 0), 0u);
  if (handheldEngineBuilt()) {
    const std::string wasm = get("/handheld/roomcast_motion.wasm");
    EXPECT_EQ(wasm.rfind(std::string("200 \0asm", 8), 0), 0u);
    EXPECT_EQ(last_type, "application/wasm");
  }
  // A plain GET of the WebSocket's path: 426, not a page.
  EXPECT_EQ(get("/handheld/ws").rfind("426 ", 0), 0u);
}

TEST_F(HandheldSocketTest, ABinaryMessageReachesTheHandlerAndItsAnswerComesBack) {
  WsClient c;
  ASSERT_EQ(c.connect(port, origin()), 101u);
  c.ws.binary(true);
  const std::string envelope("\x52\x03\x08\x01\x00", 5);  // bytes, a NUL among them
  c.ws.write(net::buffer(envelope));
  beast::flat_buffer buf;
  c.ws.read(buf);
  EXPECT_TRUE(c.ws.got_binary());
  EXPECT_EQ(beast::buffers_to_string(buf.data()), "echo:" + envelope);
  std::lock_guard lock(mutex);
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0], envelope);
  ASSERT_EQ(peers.size(), 1u);
  EXPECT_EQ(peers[0].rfind("127.0.0.1:", 0), 0u);
  EXPECT_EQ(server->stats()->webSockets(), 1);
}

TEST_F(HandheldSocketTest, AForeignOriginIsRefusedBeforeTheUpgrade) {
  EXPECT_EQ(upgradeStatus("https://evil.example"), 403);
  EXPECT_EQ(upgradeStatus("http://127.0.0.1:1"), 403);  // another port: another origin
  WsClient c;
  EXPECT_NE(c.connect(port, "https://evil.example"), 101u);
  EXPECT_EQ(c.error, websocket::error::upgrade_declined);
  EXPECT_EQ(server->stats()->originRefused(), 3u);
  {
    std::lock_guard lock(mutex);
    EXPECT_TRUE(peers.empty());  // the editor never heard of them
  }
  EXPECT_EQ(upgradeStatus(origin()), 101);
  EXPECT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return peers.size() == 1;
  }));
}

TEST_F(HandheldSocketTest, ATextMessageClosesTheSession) {
  WsClient c;
  ASSERT_EQ(c.connect(port, origin()), 101u);
  c.ws.text(true);
  c.ws.write(net::buffer(std::string("{\"dx\": 1}")));
  beast::flat_buffer buf;
  beast::error_code ec;
  c.ws.read(buf, ec);
  EXPECT_EQ(ec, websocket::error::closed);
  EXPECT_EQ(c.ws.reason().code, websocket::close_code::policy_error);
  ASSERT_TRUE(eventually([&] { return closeCount() == 1; }));
  EXPECT_EQ(refused("text"), 1u);
  std::lock_guard lock(mutex);
  EXPECT_TRUE(messages.empty());
}

TEST_F(HandheldSocketTest, AnOversizedMessageClosesTheSessionUnread) {
  WsClient c;
  ASSERT_EQ(c.connect(port, origin()), 101u);
  c.ws.binary(true);
  c.ws.write(net::buffer(std::string(1025, 'x')));
  beast::flat_buffer buf;
  beast::error_code ec;
  c.ws.read(buf, ec);
  EXPECT_TRUE(ec);
  ASSERT_TRUE(eventually([&] { return closeCount() == 1; }));
  EXPECT_EQ(refused("too_big"), 1u);
  std::lock_guard lock(mutex);
  EXPECT_TRUE(messages.empty());
}

TEST_F(HandheldSocketTest, TooManySessionsFromOneAddressAreRefused) {
  WsClient a, b, c;
  ASSERT_EQ(a.connect(port, origin()), 101u);
  ASSERT_EQ(b.connect(port, origin()), 101u);
  EXPECT_NE(c.connect(port, origin()), 101u);
  EXPECT_EQ(refused("cap"), 1u);
}

// Over the editor's HTTPS (editor.tls): the page's wss:// session works the same way, and
// closing it runs the TLS teardown (close_notify) through the stream that serves both.
TEST(HandheldSocketTls, ABinaryMessageRoundTripsOverWssAndTheSessionCloses) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("handheld_socket_tls_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string cert = (dir / "editor.crt").string(), key = (dir / "editor.key").string();
  roomcast::ensureSelfSignedCertificate(cert, key, {"127.0.0.1"});
  FrameHub hub;
  HttpServer::Options options;
  options.port = 0;
  options.tls = roomcast::makeTlsServerContext(cert, key);
  HttpCallbacks callbacks;
  callbacks.state = [] { return nlohmann::json::object(); };
  std::mutex mutex;
  std::vector<std::string> closes;
  callbacks.handheld_socket = [&](WebSocketLink link, const std::string&) {
    auto shared = std::make_shared<WebSocketLink>(std::move(link));
    WebSocketHandler h;
    h.on_message = [shared](const std::string& m) { shared->send("echo:" + m); };
    h.on_close = [&](const std::string& reason) {
      std::lock_guard lock(mutex);
      closes.push_back(reason);
    };
    return h;
  };
  HttpServer server(options, hub, callbacks);
  ASSERT_FALSE(server.start());

  net::io_context io;
  net::ssl::context client_tls(net::ssl::context::tls_client);
  client_tls.set_verify_mode(net::ssl::verify_none);  // self-signed: the page's user accepted it
  websocket::stream<beast::ssl_stream<tcp::socket>> ws(io, client_tls);
  beast::get_lowest_layer(ws).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"),
                                                    static_cast<unsigned short>(server.port())));
  ws.next_layer().handshake(net::ssl::stream_base::client);
  ws.handshake("127.0.0.1:" + std::to_string(server.port()), "/handheld/ws");
  ws.binary(true);
  ws.write(net::buffer(std::string("\x52\x00", 2)));
  beast::flat_buffer buf;
  ws.read(buf);
  EXPECT_EQ(beast::buffers_to_string(buf.data()), std::string("echo:\x52\x00", 7));
  ws.close(websocket::close_code::normal);
  EXPECT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return closes.size() == 1;
  }));
  server.stop();
  std::filesystem::remove_all(dir);
}

// The HTTP output's access rules as a deployment meets them: a non-loopback editor.http
// needs editor.http_token_file (a token file others may read is refused like a key), the
// token opens every path for other hosts, and editor.metrics_public lets a scraper read
// /metrics without it (nothing else).
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/http/http_server.hpp"
#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

roomcast::RoomConfig room(const std::string& http_host) {
  roomcast::RoomConfig r;
  r.file = "r.yaml";
  r.editor.http_host = http_host;
  r.editor.http_port = 0;
  return r;
}

HttpReply get(RequestHandler& h, const std::string& target, bool loopback,
              const std::string& auth = {}) {
  HttpRequest r;
  r.method = "GET";
  r.target = target;
  r.peer_loopback = loopback;
  r.authorization = auth;
  return h.handle(r);
}

}  // namespace

TEST(HttpToken, NonLoopbackListenNeedsATokenFile) {
  EXPECT_NO_THROW(HttpServer::optionsFrom(room("127.0.0.1")));
  try {
    HttpServer::optionsFrom(room("0.0.0.0"));
    FAIL() << "0.0.0.0 without a token was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("editor.http_token_file"), std::string::npos) << e.what();
  }
  char dir[] = "/tmp/roomcast-http-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  const std::string token = std::string(dir) + "/http.token";
  roomcast::writeSecretFile(token, "a-viewer-token\n");
  auto r = room("0.0.0.0");
  r.editor.http_token_file = token;
  EXPECT_EQ(HttpServer::optionsFrom(r).handler.token, "a-viewer-token");
  ::chmod(token.c_str(), 0644);
  EXPECT_THROW(HttpServer::optionsFrom(r), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(HttpToken, MetricsCanBePublicTheRestNot) {
  FrameHub hub;
  auto stats = std::make_shared<HttpStats>(2);
  HttpCallbacks callbacks;
  callbacks.state = [] { return nlohmann::json{{"cameras", nlohmann::json::array()}}; };
  callbacks.metrics = [](PrometheusText& text) { text.counter("roomcast_cuts_total", "cuts", 1); };
  RequestHandler::Options o;
  o.token = "s3cret";
  RequestHandler closed(o, hub, stats, callbacks);
  EXPECT_EQ(get(closed, "/metrics", false).status, 401);
  EXPECT_EQ(get(closed, "/metrics", false, "Bearer s3cret").status, 200);
  o.metrics_public = true;
  RequestHandler open(o, hub, stats, callbacks);
  EXPECT_EQ(get(open, "/metrics", false).status, 200);
  EXPECT_EQ(get(open, "/metrics?x=1", false).status, 200);
  EXPECT_EQ(get(open, "/api/state", false).status, 401);
  EXPECT_EQ(get(open, "/api/state?token=s3cret", false).status, 200);
}

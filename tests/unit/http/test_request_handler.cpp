#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

struct Fixture {
  explicit Fixture(int max_viewers = 2, std::string token = {}) {
    stats = std::make_shared<HttpStats>(max_viewers);
    RequestHandler::Options options;
    options.room_name = "testroom";
    options.camera_ids = {"cam1", "cam2"};
    options.token = std::move(token);
    HttpCallbacks callbacks;
    callbacks.state = [this] {
      if (fail_state) throw std::runtime_error("editor busy");
      return nlohmann::json{{"on_air", "cam2"}, {"cameras", nlohmann::json::array()}};
    };
    callbacks.metrics = [](PrometheusText& text) {
      text.counter("roomcast_cuts_total", "cuts", 7);
    };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  HttpReply get(const std::string& target, const std::string& method = "GET", bool loopback = true,
                const std::string& auth = {}) {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.peer_loopback = loopback;
    r.authorization = auth;
    return handler->handle(r);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  bool fail_state = false;
};

std::string header(const HttpReply& reply, const std::string& name) {
  for (const auto& [k, v] : reply.headers) {
    if (k == name) return v;
  }
  return {};
}

}  // namespace

TEST(RequestHandler, DashboardIsOneSelfContainedPage) {
  Fixture f;
  const auto reply = f.get("/");
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(reply.content_type, "text/html; charset=utf-8");
  EXPECT_NE(reply.body.find("stream.mjpg"), std::string::npos);
  EXPECT_NE(reply.body.find("api/state"), std::string::npos);
  EXPECT_NE(reply.body.find("<canvas"), std::string::npos);
  // Nothing outside is loaded: no absolute URL in src/href/url()/fetch.
  for (const char* bad : {"src=\"http", "href=\"http", "url(http", "src=\"//", "href=\"//",
                          "fetch('http", "fetch(\"http", "@import"}) {
    EXPECT_EQ(reply.body.find(bad), std::string::npos) << bad;
  }
  EXPECT_EQ(f.get("/index.html").status, 200);
}

TEST(RequestHandler, UnknownPathsAre404AndOtherMethods405) {
  Fixture f;
  EXPECT_EQ(f.get("/nothing").status, 404);
  EXPECT_EQ(f.get("/cameras/cam9/stream.mjpg").status, 404);
  EXPECT_EQ(f.get("/cameras/cam9/thumbnail.jpg").status, 404);
  EXPECT_EQ(f.get("/cameras/cam1/other").status, 404);
  EXPECT_EQ(f.get("relative").status, 400);
  const auto post = f.get("/api/state", "POST");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(header(post, "Allow"), "GET, HEAD");
  EXPECT_EQ(f.get("/stream.mjpg", "DELETE").status, 405);
  EXPECT_EQ(f.get("/", "PUT").status, 405);
  EXPECT_EQ(f.get("/nothing", "POST").status, 404);
}

TEST(RequestHandler, StreamsNameTheirFrameHubStream) {
  Fixture f;
  auto programme = f.get("/stream.mjpg?cache=1");
  EXPECT_EQ(programme.kind, HttpReply::Kind::Stream);
  EXPECT_EQ(programme.stream, "programme");
  auto cam = f.get("/cameras/cam1/stream.mjpg");
  EXPECT_EQ(cam.kind, HttpReply::Kind::Stream);
  EXPECT_EQ(cam.stream, "cam1");
  EXPECT_EQ(f.stats->viewers(), 2);
  EXPECT_EQ(f.stats->viewersByStream()["cam1"], 1);
}

TEST(RequestHandler, MaxViewersGives503UntilOneLeaves) {
  Fixture f(2);
  auto a = f.get("/stream.mjpg");
  auto b = f.get("/stream.mjpg");
  auto c = f.get("/cameras/cam2/stream.mjpg");
  EXPECT_EQ(a.kind, HttpReply::Kind::Stream);
  EXPECT_EQ(b.kind, HttpReply::Kind::Stream);
  EXPECT_EQ(c.kind, HttpReply::Kind::Response);
  EXPECT_EQ(c.status, 503);
  EXPECT_FALSE(header(c, "Retry-After").empty());
  // HEAD needs no place.
  auto head = f.get("/stream.mjpg", "HEAD");
  EXPECT_EQ(head.status, 200);
  EXPECT_TRUE(head.head);
  EXPECT_NE(head.content_type.find("multipart/x-mixed-replace"), std::string::npos);
  a = HttpReply();  // the viewer leaves
  EXPECT_EQ(f.stats->viewers(), 1);
  EXPECT_EQ(f.get("/stream.mjpg").kind, HttpReply::Kind::Stream);
}

TEST(RequestHandler, SnapshotServesAFreshFrameOrAsksToWait) {
  Fixture f;
  auto none = f.get("/snapshot.jpg");
  EXPECT_EQ(none.kind, HttpReply::Kind::Snapshot);
  EXPECT_EQ(none.stream, "programme");
  auto jpeg = std::make_shared<const std::string>("\xFF\xD8jpeg\xFF\xD9");
  f.hub.publish("programme", jpeg, 1);
  auto fresh = f.get("/snapshot.jpg");
  EXPECT_EQ(fresh.kind, HttpReply::Kind::Response);
  EXPECT_EQ(fresh.status, 200);
  EXPECT_EQ(fresh.content_type, "image/jpeg");
  EXPECT_EQ(fresh.jpeg.get(), jpeg.get());
  EXPECT_EQ(f.handler->snapshotReply(std::nullopt, false).status, 503);
  EXPECT_EQ(f.get("/cameras/cam1/snapshot.jpg").kind, HttpReply::Kind::Snapshot);
}

TEST(RequestHandler, ThumbnailIsTheLatestFromTheWorker) {
  Fixture f;
  EXPECT_EQ(f.get("/cameras/cam1/thumbnail.jpg").status, 503);
  f.hub.publish(thumbnailStream("cam1"), std::make_shared<const std::string>("thumb"), 1);
  const auto reply = f.get("/cameras/cam1/thumbnail.jpg?t=3");
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(*reply.jpeg, "thumb");
  EXPECT_EQ(reply.bodySize(), 5u);
}

TEST(RequestHandler, StateMergesTheEditorDocumentWithViewers) {
  Fixture f;
  auto viewer = f.get("/stream.mjpg");
  f.hub.publish("programme", std::make_shared<const std::string>("x"), 1);
  const auto reply = f.get("/api/state");
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(reply.content_type, "application/json");
  const auto state = nlohmann::json::parse(reply.body);
  EXPECT_EQ(state["on_air"], "cam2");
  EXPECT_EQ(state["room"], "testroom");
  EXPECT_EQ(state["viewers"], 1);
  EXPECT_EQ(state["http"]["viewers_by_stream"]["programme"], 1);
  EXPECT_EQ(state["http"]["streams"]["programme"]["frames"], 1);
  f.fail_state = true;
  EXPECT_EQ(f.get("/api/state").status, 500);
}

TEST(RequestHandler, MetricsHaveTheEditorsAndTheServersOwn) {
  Fixture f;
  auto viewer = f.get("/stream.mjpg");
  f.stats->countRequest(200);
  const auto reply = f.get("/metrics");
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(reply.content_type.rfind("text/plain; version=0.0.4", 0), 0u);
  EXPECT_NE(reply.body.find("roomcast_cuts_total 7\n"), std::string::npos);
  EXPECT_NE(reply.body.find("roomcast_viewers 1\n"), std::string::npos);
  EXPECT_NE(reply.body.find("roomcast_http_requests_total{code=\"200\"} 1\n"), std::string::npos);
  EXPECT_NE(reply.body.find("# TYPE roomcast_http_frame_latency_seconds histogram"),
            std::string::npos);
}

TEST(RequestHandler, TokenIsRequiredFromEveryPeerLoopbackToo) {
  Fixture f(2, "s3cret");
  EXPECT_EQ(f.get("/api/state", "GET", true).status, 401);
  EXPECT_EQ(f.get("/", "GET", true).status, 401);
  EXPECT_EQ(f.get("/stream.mjpg", "GET", true).status, 401);
  EXPECT_EQ(f.get("/api/state", "GET", false).status, 401);
  EXPECT_EQ(f.get("/api/state?token=wrong", "GET", true).status, 401);
  EXPECT_EQ(f.get("/api/state?a=1&token=s3cret", "GET", false).status, 200);
  EXPECT_EQ(f.get("/api/state?token=s3cret", "GET", true).status, 200);
  EXPECT_EQ(f.get("/api/state", "GET", true, "Bearer s3cret").status, 200);
  EXPECT_EQ(f.get("/api/state", "GET", false, "Bearer s3cre").status, 401);
  EXPECT_EQ(f.stats->unauthorized(), 6u);
}

TEST(RequestHandler, WithoutATokenOnlyLoopbackPeersAreServed) {
  Fixture f;
  const auto local = f.get("/api/state", "GET", true);
  EXPECT_EQ(local.status, 200);
  EXPECT_TRUE(local.authenticated);
  EXPECT_EQ(f.get("/api/state", "GET", false).status, 401);
}

TEST(RequestHandler, ResponseHeadHasLengthAndConnection) {
  HttpReply reply = textReply(404, "gone\n");
  const std::string head = responseHead(reply, 1, true);
  EXPECT_EQ(head.rfind("HTTP/1.1 404 Not Found\r\n", 0), 0u);
  EXPECT_NE(head.find("Content-Length: 5\r\n"), std::string::npos);
  EXPECT_NE(head.find("Connection: keep-alive\r\n"), std::string::npos);
  EXPECT_EQ(head.substr(head.size() - 4), "\r\n\r\n");
  EXPECT_NE(responseHead(reply, 0, false).find("HTTP/1.0 404"), std::string::npos);
}

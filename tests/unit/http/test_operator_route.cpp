// POST /api/operator, the dashboard's pin / wide / auto buttons: guarded as the other
// state-changing route (POST only, the X-Requested-With header, the token off loopback),
// counted when refused before the editor, and the editor's answer (status, JSON) passed on
// with the body and who sent it.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

struct Fixture {
  explicit Fixture(bool with_operator = true) {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.room_name = "testroom";
    options.camera_ids = {"cam1", "cam2"};
    options.token = "s3cret-token";
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json::object(); };
    callbacks.metrics = [](PrometheusText&) {};
    if (with_operator)
      callbacks.operator_request = [this](const std::string& body, const std::string& who) {
        bodies.push_back(body);
        whos.push_back(who);
        HttpCallbacks::ApiReply r;
        r.status = body.find("cam9") != std::string::npos ? 404 : 200;
        r.body = {{"ok", r.status == 200}};
        if (r.status == 404) r.body["error"] = "no camera in " + body;  // as the editor quotes
        return r;
      };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  HttpReply send(const std::string& method, const std::string& target, const std::string& header,
                 const std::string& body, bool loopback = true) {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.requested_with = header;
    r.peer_loopback = loopback;
    r.peer = loopback ? "127.0.0.1:40000" : "10.0.0.7:50122";
    // On loopback the dashboard's cookie (set when it was opened with ?token=); the token is
    // required from every peer.
    if (loopback) r.cookie = RequestHandler::cookieName(0) + "=s3cret-token";
    r.body = body;
    return handler->handle(r);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  std::vector<std::string> bodies, whos;
};

const std::string kPin = R"({"mode":"pin","camera":"cam2"})";

}  // namespace

TEST(OperatorRoute, PostWithTheHeaderReachesTheEditor) {
  Fixture f;
  const auto ok = f.send("POST", "/api/operator", "roomcast", kPin);
  EXPECT_EQ(ok.status, 200);
  EXPECT_EQ(ok.content_type, "application/json");
  EXPECT_EQ(nlohmann::json::parse(ok.body)["ok"], true);
  const auto remote =
      f.send("POST", "/api/operator?token=s3cret-token", "roomcast", kPin, /*loopback=*/false);
  EXPECT_EQ(remote.status, 200);
  // The editor's refusal passes through with its status.
  EXPECT_EQ(f.send("POST", "/api/operator", "roomcast", R"({"mode":"pin","camera":"cam9"})").status,
            404);
  ASSERT_EQ(f.bodies.size(), 3u);
  EXPECT_EQ(f.bodies[0], kPin);
  EXPECT_EQ(f.whos[0], "127.0.0.1:40000 (token)");  // a token is configured
  EXPECT_EQ(f.whos[1], "10.0.0.7:50122 (token)");
  EXPECT_EQ(f.stats->operatorRefused(), 0u);
}

TEST(OperatorRoute, RefusedWithoutTokenHeaderOrPostAndCounted) {
  Fixture f;
  const auto anonymous = f.send("POST", "/api/operator", "roomcast", kPin, /*loopback=*/false);
  EXPECT_EQ(anonymous.status, 401);
  EXPECT_EQ(f.send("POST", "/api/operator?token=wrong", "roomcast", kPin, false).status, 401);
  const auto form = f.send("POST", "/api/operator", "", kPin);  // a form POST of another site
  EXPECT_EQ(form.status, 403);
  EXPECT_NE(form.body.find("X-Requested-With"), std::string::npos);
  const auto get = f.send("GET", "/api/operator", "roomcast", "");
  EXPECT_EQ(get.status, 405);
  EXPECT_TRUE(f.bodies.empty());
  EXPECT_EQ(f.stats->operatorRefused(), 4u);
  EXPECT_EQ(f.handler->stateDocument()["http"]["operator_refused"], 4);
  EXPECT_NE(f.handler->metricsText().find("roomcast_http_operator_refused_total 4"),
            std::string::npos);
}

// The editor's answer may quote the request's bytes (an unknown camera's name): not UTF-8,
// it is still answered (U+FFFD), not thrown out of the HTTP thread.
TEST(OperatorRoute, AnAnswerQuotingBytesThatAreNotUtf8IsSent) {
  Fixture f;
  HttpReply reply;
  EXPECT_NO_THROW(reply = f.send("POST", "/api/operator", "roomcast",
                                 "{\"mode\":\"pin\",\"camera\":\"cam9\x97\"}"));
  EXPECT_EQ(reply.status, 404);
}

TEST(OperatorRoute, EditorWithoutDirector) {
  Fixture f(false);
  EXPECT_EQ(f.send("POST", "/api/operator", "roomcast", kPin).status, 404);
}

TEST(OperatorRoute, DashboardHasTheButtons) {
  Fixture f;
  const auto page = f.send("GET", "/", "", "");
  for (const char* needle :
       {"api/operator", "class=\"pin\"", "id=\"op-wide\"", "id=\"op-auto\"", "id=\"op-mode\""})
    EXPECT_NE(page.body.find(needle), std::string::npos) << needle;
}

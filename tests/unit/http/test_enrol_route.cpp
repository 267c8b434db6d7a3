// POST /api/enrol, the dashboard's click-to-enrol (a shift-click on a camera image): guarded
// as the operator's route (the token from every client, POST only, the X-Requested-With header,
// an Origin of the dashboard), and the editor's answer passed on with the body and who sent it.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

struct Fixture {
  explicit Fixture(bool with_enrol = true) {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.room_name = "testroom";
    options.camera_ids = {"cam1", "cam2"};
    options.token = "s3cret-token";
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json::object(); };
    callbacks.metrics = [](PrometheusText&) {};
    if (with_enrol)
      callbacks.enrol_request = [this](const std::string& body, const std::string& who) {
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

const std::string kClick = R"({"camera":"cam2","x":0.4,"y":0.3})";

}  // namespace

TEST(EnrolRoute, PostWithTheHeaderAndTokenReachesTheEditor) {
  Fixture f;
  const auto ok = f.send("POST", "/api/enrol", "roomcast", kClick);
  EXPECT_EQ(ok.status, 200);
  ASSERT_EQ(f.bodies.size(), 1u);
  EXPECT_EQ(f.bodies[0], kClick);
  EXPECT_NE(f.whos[0].find("127.0.0.1:40000"), std::string::npos);
  EXPECT_EQ(f.send("POST", "/api/enrol?token=s3cret-token", "roomcast", kClick, false).status, 200);
  // The editor's refusal (an unknown camera) comes back as it said.
  const auto unknown = f.send("POST", "/api/enrol", "roomcast", R"({"camera":"cam9","x":0,"y":0})");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(unknown.body.find("cam9"), std::string::npos);
}

TEST(EnrolRoute, RefusedWithoutTokenHeaderPostOrTheDashboardsOrigin) {
  Fixture f;
  EXPECT_EQ(f.send("POST", "/api/enrol", "roomcast", kClick, /*loopback=*/false).status, 401);
  EXPECT_EQ(f.send("POST", "/api/enrol?token=wrong", "roomcast", kClick, false).status, 401);
  const auto form = f.send("POST", "/api/enrol", "", kClick);  // a form POST of another site
  EXPECT_EQ(form.status, 403);
  EXPECT_NE(form.body.find("X-Requested-With"), std::string::npos);
  EXPECT_EQ(f.send("GET", "/api/enrol", "roomcast", "").status, 405);
  HttpRequest r;
  r.method = "POST";
  r.target = "/api/enrol";
  r.requested_with = "roomcast";
  r.peer = "127.0.0.1:40000";
  r.cookie = RequestHandler::cookieName(0) + "=s3cret-token";
  r.origin = "http://evil.example";
  r.body = kClick;
  EXPECT_EQ(f.handler->handle(r).status, 403);
  EXPECT_TRUE(f.bodies.empty());
}

TEST(EnrolRoute, EditorWithoutEnrolmentAnswers404) {
  Fixture f(false);
  EXPECT_EQ(f.send("POST", "/api/enrol", "roomcast", kClick).status, 404);
}

TEST(EnrolRoute, DashboardHasTheClickHandler) {
  Fixture f;
  const auto page = f.send("GET", "/", "", "");
  for (const char* needle : {"api/enrol", "shiftKey", "enrolAt("})
    EXPECT_NE(page.body.find(needle), std::string::npos) << needle;
}

// POST /api/pairing/open, the dashboard's "open pairing" button: only POST, only with the
// X-Requested-With header (another site's page cannot send it), the token as everywhere; the
// answer carries the window's code, and an editor that does not pair answers 404.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

struct Fixture {
  explicit Fixture(bool pairs = true) {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.room_name = "testroom";
    options.camera_ids = {"cam1"};
    options.token = "s3cret-token";
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json::object(); };
    callbacks.metrics = [](PrometheusText&) {};
    callbacks.open_pairing = [this, pairs](const std::string& who) -> nlohmann::json {
      opened_by.push_back(who);
      if (!pairs) return nullptr;
      return {{"open", true}, {"code", "123456"}, {"expires_in_s", 300}};
    };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  HttpReply send(const std::string& method, const std::string& header, bool token = true) {
    HttpRequest r;
    r.method = method;
    r.target = "/api/pairing/open";
    r.requested_with = header;
    r.peer_loopback = false;
    r.peer = "192.0.2.7:5000";
    if (token) r.authorization = "Bearer s3cret-token";
    return handler->handle(r);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  std::vector<std::string> opened_by;
};

}  // namespace

TEST(PairingRoute, PostWithTheHeaderOpensAWindowAndAnswersItsCode) {
  Fixture f;
  const auto ok = f.send("POST", "roomcast");
  ASSERT_EQ(ok.status, 200);
  const auto body = nlohmann::json::parse(ok.body);
  EXPECT_EQ(body["open"], true);
  EXPECT_EQ(body["code"], "123456");
  ASSERT_EQ(f.opened_by.size(), 1u);
  EXPECT_EQ(f.opened_by[0], "192.0.2.7:5000 (token)");
}

TEST(PairingRoute, RefusedWithoutPostHeaderOrToken) {
  Fixture f;
  EXPECT_EQ(f.send("GET", "roomcast").status, 405);
  EXPECT_EQ(f.send("POST", "").status, 403);  // a form POST from another site
  EXPECT_EQ(f.send("POST", "roomcast", false).status, 401);
  EXPECT_TRUE(f.opened_by.empty());
}

TEST(PairingRoute, EditorWithoutPairingAnswers404) {
  Fixture f(false);
  EXPECT_EQ(f.send("POST", "roomcast").status, 404);
}

TEST(PairingRoute, DashboardHasTheButton) {
  Fixture f;
  HttpRequest r;
  r.method = "GET";
  r.target = "/";
  r.authorization = "Bearer s3cret-token";
  const auto page = f.handler->handle(r);
  EXPECT_NE(page.body.find("api/pairing/open"), std::string::npos);
  EXPECT_NE(page.body.find("button class=\"pair-open\""), std::string::npos);
}

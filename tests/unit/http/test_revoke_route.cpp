// POST /api/handhelds/ID/revoke, the dashboard's revoke button: only POST, only with the
// X-Requested-With header (another site's page cannot send it), the token off loopback as
// everywhere, and the editor's answer passed on.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

struct Fixture {
  explicit Fixture(bool with_revoke = true) {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.room_name = "testroom";
    options.camera_ids = {"cam1"};
    options.token = "s3cret-token";
    HttpCallbacks callbacks;
    callbacks.state = [] { return nlohmann::json::object(); };
    callbacks.metrics = [](PrometheusText&) {};
    if (with_revoke)
      callbacks.revoke_handheld = [this](const std::string& id) -> std::string {
        revoked.push_back(id);
        return id == "tablet-1" ? "" : "handheld '" + id + "' is not paired";
      };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  // with_token: the dashboard's cookie (set when it was opened with ?token=).
  HttpReply send(const std::string& method, const std::string& target, const std::string& header,
                 bool with_token = true) {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.requested_with = header;
    r.peer_loopback = true;
    if (with_token) r.cookie = RequestHandler::cookieName(0) + "=s3cret-token";
    return handler->handle(r);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  std::vector<std::string> revoked;
};

}  // namespace

TEST(RevokeRoute, PostWithTheHeaderRevokes) {
  Fixture f;
  const auto ok = f.send("POST", "/api/handhelds/tablet-1/revoke", "roomcast");
  EXPECT_EQ(ok.status, 200);
  EXPECT_EQ(nlohmann::json::parse(ok.body)["revoked"], true);
  const auto unknown = f.send("POST", "/api/handhelds/nobody/revoke", "roomcast");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(nlohmann::json::parse(unknown.body)["error"].get<std::string>().find("not paired"),
            std::string::npos);
  EXPECT_EQ(f.revoked, (std::vector<std::string>{"tablet-1", "nobody"}));
}

TEST(RevokeRoute, RefusedWithoutPostHeaderOrToken) {
  Fixture f;
  const auto get = f.send("GET", "/api/handhelds/tablet-1/revoke", "roomcast");
  EXPECT_EQ(get.status, 405);
  EXPECT_EQ(f.send("POST", "/api/handhelds/tablet-1/revoke", "").status, 403);  // a form POST
  EXPECT_EQ(f.send("POST", "/api/handhelds/tablet-1/revoke", "XMLHttpRequest").status, 403);
  // Without the token (loopback too) it is refused first, as every path.
  EXPECT_EQ(f.send("POST", "/api/handhelds/tablet-1/revoke", "roomcast", false).status, 401);
  EXPECT_EQ(
      f.send("POST", "/api/handhelds/tablet-1/revoke?token=s3cret-token", "roomcast", false).status,
      200);
  EXPECT_EQ(f.revoked, (std::vector<std::string>{"tablet-1"}));
}

// An id that is not UTF-8 (the path's bytes) is answered, not thrown out of the HTTP thread
// by the JSON writer (found by fuzz_http_request).
TEST(RevokeRoute, AnIdThatIsNotUtf8IsAnsweredWithoutAnException) {
  Fixture f;
  HttpReply reply;
  EXPECT_NO_THROW(reply = f.send("POST", "/api/handhelds/ta\x97\x93-1/revoke", "roomcast"));
  EXPECT_EQ(reply.status, 404);
  EXPECT_NE(nlohmann::json::parse(reply.body)["id"].get<std::string>().find("\xEF\xBF\xBD"),
            std::string::npos);  // U+FFFD
}

TEST(RevokeRoute, EditorWithoutPairing) {
  Fixture f(false);
  EXPECT_EQ(f.send("POST", "/api/handhelds/tablet-1/revoke", "roomcast").status, 404);
}

TEST(RevokeRoute, DashboardHasTheButton) {
  Fixture f;
  const auto page = f.send("GET", "/", "");
  EXPECT_NE(page.body.find("button class=\"revoke\""), std::string::npos);
  EXPECT_NE(page.body.find("X-Requested-With"), std::string::npos);
}

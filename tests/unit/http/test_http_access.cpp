// The HTTP output's access checks as a browser meets them: the dashboard opened once with
// ?token= sets an HttpOnly, SameSite=Strict cookie that opens every path; a Host that is not
// one of the editor's names is refused (DNS rebinding); a state-changing request or a
// WebSocket upgrade from another Origin is refused; every response carries the security
// headers; the pairing code is only in an authenticated state document; a refused request's
// reply is marked so that the session closes the connection.
#include <openssl/evp.h>

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "roomcast/http/mjpeg.hpp"
#include "roomcast/http/request_handler.hpp"

using namespace roomcast::http;

namespace {

const std::string kToken = "s3cret-token";

struct Fixture {
  explicit Fixture(std::string token = kToken, bool https = false) {
    stats = std::make_shared<HttpStats>(2);
    RequestHandler::Options options;
    options.camera_ids = {"cam1"};
    options.token = std::move(token);
    options.allowed_hosts = {"127.0.0.1", "localhost", "::1", "Lecture-PC.local"};
    options.https = https;
    HttpCallbacks callbacks;
    callbacks.state = [] {
      return nlohmann::json{{"pairing", {{"enabled", true}, {"code", "482913"}}}};
    };
    callbacks.operator_request = [this](const std::string&, const std::string&) {
      ++operator_calls;
      return HttpCallbacks::ApiReply{200, {{"ok", true}}};
    };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
  }
  // A request as the session hands it over: a client on loopback, to 127.0.0.1:8080.
  HttpRequest request(const std::string& method, const std::string& target) const {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.host = "127.0.0.1:8080";
    r.peer_loopback = true;
    r.peer = "127.0.0.1:40000";
    r.local_address = "127.0.0.1";
    r.local_port = 8080;
    return r;
  }
  HttpRequest post(const std::string& origin) const {
    HttpRequest r = request("POST", "/api/operator");
    r.requested_with = "roomcast";
    r.cookie = RequestHandler::cookieName(8080) + "=" + kToken;
    r.origin = origin;
    r.body = R"({"mode":"wide"})";
    return r;
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
  int operator_calls = 0;
};

std::string header(const HttpReply& reply, const std::string& name) {
  for (const auto& [k, v] : reply.headers)
    if (k == name) return v;
  return {};
}

}  // namespace

TEST(HttpAccess, TheTokenInTheUrlSetsACookieThatOpensEveryPath) {
  Fixture f;
  const auto page = f.handler->handle(f.request("GET", "/?token=" + kToken));
  ASSERT_EQ(page.status, 200);
  const std::string cookie = header(page, "Set-Cookie");
  EXPECT_EQ(cookie, "roomcast_token_8080=" + kToken + "; Path=/; HttpOnly; SameSite=Strict");
  // A Bearer client gets it too.
  auto bearer = f.request("GET", "/api/state");
  bearer.authorization = "Bearer " + kToken;
  EXPECT_NE(header(f.handler->handle(bearer), "Set-Cookie"), "");

  // The page's fetches and <img> streams carry only the cookie.
  for (const char* path : {"/api/state", "/stream.mjpg", "/cameras/cam1/snapshot.jpg", "/"}) {
    auto r = f.request("GET", path);
    r.cookie = "theme=dark; roomcast_token_8080=" + kToken;
    const auto reply = f.handler->handle(r);
    EXPECT_NE(reply.status, 401) << path;
    EXPECT_TRUE(reply.authenticated) << path;
    EXPECT_EQ(header(reply, "Set-Cookie"), "") << path;  // already has it
  }
  // The page's URLs also carry ?token=: no new cookie when it has the right one.
  auto both = f.request("GET", "/api/state?token=" + kToken);
  both.cookie = "roomcast_token_8080=" + kToken;
  EXPECT_EQ(header(f.handler->handle(both), "Set-Cookie"), "");
  auto wrong = f.request("GET", "/api/state");
  wrong.cookie = "roomcast_token_8080=guess";
  EXPECT_EQ(f.handler->handle(wrong).status, 401);
  // A cookie set by another editor on another port of the same host does not count.
  auto other_port = f.request("GET", "/api/state");
  other_port.cookie = "roomcast_token_9090=" + kToken;
  EXPECT_EQ(f.handler->handle(other_port).status, 401);
}

TEST(HttpAccess, TheCookieIsSecureOverHttps) {
  Fixture f(kToken, /*https=*/true);
  const auto page = f.handler->handle(f.request("GET", "/?token=" + kToken));
  EXPECT_NE(header(page, "Set-Cookie").find("; Secure"), std::string::npos);
}

TEST(HttpAccess, AHostNotOfThisEditorIsRefusedAndCounted) {
  Fixture f;
  auto r = f.request("GET", "/api/state?token=" + kToken);
  for (const char* host :
       {"127.0.0.1:8080", "localhost", "LOCALHOST.:8080", "lecture-pc.local", "[::1]:8080", ""}) {
    r.host = host;
    EXPECT_EQ(f.handler->handle(r).status, 200) << host;
  }
  // A page of evil.example whose name now resolves to 127.0.0.1 (DNS rebinding) sends its own
  // name; malformed values are refused as well.
  for (const char* host : {"evil.example:8080", "evil.example", "127.0.0.1.evil.example", "a b",
                           "127.0.0.1:80:80", "[::1", "127.0.0.1:99999", "localhost,x"}) {
    r.host = host;
    const auto reply = f.handler->handle(r);
    EXPECT_EQ(reply.status, 421) << host;
    EXPECT_FALSE(reply.authenticated) << host;
    EXPECT_NE(reply.body.find("editor.http_hosts"), std::string::npos);
  }
  EXPECT_EQ(f.stats->hostRefused(), 8u);
  // The Host is checked without a token configured too (a loopback dashboard).
  Fixture open("");
  auto o = open.request("GET", "/api/state");
  o.host = "evil.example:8080";
  EXPECT_EQ(open.handler->handle(o).status, 421);
  // The address the connection arrived at is always a valid Host (a wildcard listener).
  o.host = "10.1.2.3:8080";
  o.local_address = "10.1.2.3";
  EXPECT_EQ(open.handler->handle(o).status, 200);
}

TEST(HttpAccess, AStateChangingRequestNeedsThisOriginOrNone) {
  Fixture f;
  EXPECT_EQ(f.handler->handle(f.post("")).status, 200);  // curl, the CLI: no Origin
  EXPECT_EQ(f.handler->handle(f.post("http://127.0.0.1:8080")).status, 200);
  EXPECT_EQ(f.handler->handle(f.post("http://lecture-pc.local:8080")).status, 200);
  EXPECT_EQ(f.operator_calls, 3);
  // Another site; another port of this host (same site to SameSite, so the cookie comes
  // along); another scheme; nonsense.
  for (const char* origin :
       {"http://evil.example:8080", "http://127.0.0.1:3000", "http://127.0.0.1",
        "https://127.0.0.1:8080", "null", "http://127.0.0.1:8080/path"}) {
    const auto reply = f.handler->handle(f.post(origin));
    EXPECT_EQ(reply.status, 403) << origin;
    EXPECT_FALSE(reply.authenticated) << origin;
  }
  EXPECT_EQ(f.operator_calls, 3);
  EXPECT_EQ(f.stats->originRefused(), 6u);
  EXPECT_EQ(f.stats->operatorRefused(), 6u);
  // Every other method than GET/HEAD is checked (the revoke, routes to come).
  auto revoke = f.post("http://evil.example:8080");
  revoke.target = "/api/handhelds/tablet-1/revoke";
  EXPECT_EQ(f.handler->handle(revoke).status, 403);
  // A GET with a foreign Origin (an <img> of another page) is not state-changing...
  auto get = f.request("GET", "/api/state?token=" + kToken);
  get.origin = "http://evil.example";
  EXPECT_EQ(f.handler->handle(get).status, 200);
  // ... but a WebSocket upgrade is.
  get.upgrade = "WebSocket";
  EXPECT_EQ(f.handler->handle(get).status, 403);
  // Over HTTPS the Origin must say https, port 443 when it names none.
  Fixture tls(kToken, true);
  auto p = tls.post("https://127.0.0.1:8080");
  EXPECT_EQ(tls.handler->handle(p).status, 200);
  p.origin = "http://127.0.0.1:8080";
  EXPECT_EQ(tls.handler->handle(p).status, 403);
}

TEST(HttpAccess, EveryResponseCarriesTheSecurityHeaders) {
  Fixture f;
  std::vector<HttpReply> replies;
  replies.push_back(f.handler->handle(f.request("GET", "/?token=" + kToken)));
  replies.push_back(f.handler->handle(f.request("GET", "/api/state?token=" + kToken)));
  replies.push_back(f.handler->handle(f.request("GET", "/nothing?token=" + kToken)));
  replies.push_back(f.handler->handle(f.request("GET", "/api/state")));  // 401
  auto bad_host = f.request("GET", "/");
  bad_host.host = "evil.example";
  replies.push_back(f.handler->handle(bad_host));                       // 421
  replies.push_back(f.handler->handle(f.post("http://evil.example")));  // 403
  std::vector<std::string> heads;
  for (const auto& reply : replies) heads.push_back(responseHead(reply, 1, true));
  heads.push_back(mjpegResponseHead());
  for (const auto& head : heads) {
    for (const char* line :
         {"\r\nX-Content-Type-Options: nosniff\r\n", "\r\nX-Frame-Options: DENY\r\n",
          "\r\nReferrer-Policy: no-referrer\r\n", "\r\nContent-Security-Policy: "}) {
      EXPECT_NE(head.find(line), std::string::npos) << line << " missing in\n" << head;
    }
    EXPECT_NE(head.find("frame-ancestors 'none'"), std::string::npos) << head;
    // One policy only (a second would be enforced as well and could contradict it).
    EXPECT_EQ(head.find("Content-Security-Policy:"), head.rfind("Content-Security-Policy:"));
  }
}

TEST(HttpAccess, TheDashboardPolicyAllowsItsOwnScriptOnly) {
  Fixture f;
  const auto page = f.handler->handle(f.request("GET", "/?token=" + kToken));
  const std::string head = responseHead(page, 1, true);
  const std::size_t at = head.find("Content-Security-Policy: ");
  ASSERT_NE(at, std::string::npos);
  const std::string csp = head.substr(at, head.find("\r\n", at) - at);
  EXPECT_NE(csp.find("default-src 'self'"), std::string::npos) << csp;
  EXPECT_NE(csp.find("connect-src 'self'"), std::string::npos) << csp;
  EXPECT_EQ(csp.find("unsafe-eval"), std::string::npos) << csp;
  // The hash in script-src is the page's inline script's: a browser runs it.
  const std::size_t open = page.body.find("<script>");
  const std::size_t close = page.body.find("</script>");
  ASSERT_NE(open, std::string::npos);
  ASSERT_NE(close, std::string::npos);
  const std::string script = page.body.substr(open + 8, close - open - 8);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  EVP_Digest(script.data(), script.size(), digest, &size, EVP_sha256(), nullptr);
  unsigned char b64[128];
  const int n = EVP_EncodeBlock(b64, digest, static_cast<int>(size));
  const std::string hash = "'sha256-" + std::string(reinterpret_cast<char*>(b64), n) + "'";
  EXPECT_NE(csp.find("script-src " + hash), std::string::npos) << csp << "\nexpected " << hash;
  EXPECT_EQ(page.body.find("<script", close), std::string::npos) << "a second script";
}

TEST(HttpAccess, ThePairingCodeOnlyReachesAnAuthenticatedDashboard) {
  Fixture f;
  // A local user or a rebound page without the token: no state, no code.
  const auto anonymous = f.handler->handle(f.request("GET", "/api/state"));
  EXPECT_EQ(anonymous.status, 401);
  EXPECT_EQ(anonymous.body.find("482913"), std::string::npos);
  const auto dashboard = f.handler->handle(f.request("GET", "/api/state?token=" + kToken));
  EXPECT_EQ(nlohmann::json::parse(dashboard.body)["pairing"]["code"], "482913");
  EXPECT_FALSE(f.handler->stateDocument(false)["pairing"].contains("code"));
  EXPECT_EQ(f.handler->stateDocument(false)["pairing"]["enabled"], true);
  // Without a token configured, loopback counts as authenticated.
  Fixture open("");
  const auto local = open.handler->handle(open.request("GET", "/api/state"));
  EXPECT_EQ(nlohmann::json::parse(local.body)["pairing"]["code"], "482913");
}

TEST(HttpAccess, RefusedRepliesCloseTheConnection) {
  Fixture f;
  const auto ok = f.handler->handle(f.request("GET", "/api/state?token=" + kToken));
  EXPECT_TRUE(ok.authenticated);
  const auto unauthorized = f.handler->handle(f.request("GET", "/api/state"));
  EXPECT_EQ(unauthorized.status, 401);
  EXPECT_FALSE(unauthorized.authenticated);
  EXPECT_EQ(header(unauthorized, "WWW-Authenticate"), "Bearer");
  // The session answers keep_alive = reply.authenticated && the client's wish.
  EXPECT_NE(responseHead(unauthorized, 1, false).find("Connection: close\r\n"), std::string::npos);
}

TEST(HttpAccess, SplitsHostHeaders) {
  std::string host;
  int port = -1;
  EXPECT_TRUE(splitHostHeader("[::1]:8080", host, port));
  EXPECT_EQ(host, "::1");
  EXPECT_EQ(port, 8080);
  EXPECT_TRUE(splitHostHeader("Name.Local.", host, port));
  EXPECT_EQ(host, "name.local");
  EXPECT_EQ(port, 0);
  EXPECT_FALSE(splitHostHeader("", host, port));
  EXPECT_FALSE(splitHostHeader(":80", host, port));
  EXPECT_FALSE(splitHostHeader("x:", host, port));
  EXPECT_FALSE(splitHostHeader("x:0", host, port));
  EXPECT_FALSE(splitHostHeader("[zz]:80", host, port));
}

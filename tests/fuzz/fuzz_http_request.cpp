// libFuzzer target: the HTTP port's request path without a socket. Hostile bytes go through
// Beast's request_parser (the session's header and body limits), requestFrom() and the
// RequestHandler (access checks: Host, token, cookie, Origin; the routes, the operator and
// revoke callbacks, the state document), then responseHead(). The first byte picks the
// peer (loopback or not) and whether a token is configured. Nothing may crash or leak, and
// the access rules must hold on every input: a request without the token never gets a 2xx
// (with a token configured) but for the phone page's static files, a refused reply is never
// marked authenticated, the pairing code never appears in a reply to an unauthenticated
// request, every head carries the security headers, and a refused reply's head says
// Connection: close.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "roomcast/http/request_handler.hpp"
#include "roomcast/http/request_reader.hpp"

namespace bhttp = boost::beast::http;
using namespace roomcast::http;

namespace {

const std::string kToken = "fuzz-token-0123456789";
const std::string kPairingCode = "918273";

struct Harness {
  explicit Harness(bool with_token) {
    stats = std::make_shared<HttpStats>(4);
    RequestHandler::Options options;
    options.room_name = "fuzz";
    options.camera_ids = {"cam1", "cam2"};
    options.token = with_token ? kToken : std::string();
    options.allowed_hosts = {"127.0.0.1", "localhost", "::1", "lecture-pc.local"};
    HttpCallbacks callbacks;
    callbacks.state = [] {
      return nlohmann::json{{"on_air", "cam1"},
                            {"pairing", {{"enabled", true}, {"code", kPairingCode}}}};
    };
    callbacks.metrics = [](PrometheusText& text) {
      text.counter("roomcast_cuts_total", "cuts", 1);
    };
    callbacks.revoke_handheld = [](const std::string& id) -> std::string {
      return id == "tablet-1" ? "" : "not paired";
    };
    callbacks.operator_request = [](const std::string& body, const std::string&) {
      // As the editor does: the body is JSON from the network, parsed without exceptions.
      const auto json = nlohmann::json::parse(body, nullptr, false);
      return HttpCallbacks::ApiReply{json.is_discarded() ? 400 : 200, {{"ok", true}}};
    };
    handler = std::make_unique<RequestHandler>(options, hub, stats, callbacks);
    // A fresh frame, so snapshots and thumbnails are served from the hub too.
    hub.publish(kProgrammeStream, std::make_shared<const std::string>("\xFF\xD8jpeg\xFF\xD9"), 1);
    hub.publish(thumbnailStream("cam1"), std::make_shared<const std::string>("\xFF\xD8t\xFF\xD9"),
                1);
  }
  FrameHub hub;
  std::shared_ptr<HttpStats> stats;
  std::unique_ptr<RequestHandler> handler;
};

void check(bool condition) {
  if (!condition) std::abort();
}

bool carriesSecurityHeaders(const std::string& head) {
  return head.find("\r\nX-Content-Type-Options: nosniff\r\n") != std::string::npos &&
         head.find("\r\nX-Frame-Options: DENY\r\n") != std::string::npos &&
         head.find("\r\nReferrer-Policy: no-referrer\r\n") != std::string::npos &&
         head.find("frame-ancestors 'none'") != std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool loopback = (data[0] & 1) != 0;
  const bool with_token = (data[0] & 2) != 0;
  static Harness token_harness(true);
  static Harness open_harness(false);
  Harness& h = with_token ? token_harness : open_harness;

  // As HttpSession reads: one request, the session's limits, the bytes in one buffer.
  bhttp::request_parser<bhttp::string_body> parser;
  parser.header_limit(8 * 1024);
  parser.body_limit(64 * 1024);
  parser.eager(true);
  boost::beast::error_code ec;
  parser.put(boost::asio::buffer(data + 1, size - 1), ec);
  if (ec == bhttp::error::need_more) parser.put_eof(ec);
  if (ec || !parser.is_done()) return 0;

  HttpRequest request = requestFrom(parser.get());
  request.peer_loopback = loopback;
  request.peer = loopback ? "127.0.0.1:40000" : "10.0.0.7:50122";
  request.local_address = "127.0.0.1";
  request.local_port = 8080;
  HttpReply reply = h.handler->handle(request);

  const bool has_token =
      request.authorization == "Bearer " + kToken ||
      request.target.find("token=" + kToken) != std::string::npos ||
      request.cookie.find(RequestHandler::cookieName(8080) + "=" + kToken) != std::string::npos;
  const bool may_pass = with_token ? has_token : loopback;
  // The phone page's static files are public (a phone that scanned the pairing code has no
  // token; its WebSocket authenticates as a handheld): the one 2xx without the token.
  const std::string path = request.target.substr(0, request.target.find('?'));
  const bool phone_page = path == "/handheld" || path.rfind("/handheld/", 0) == 0;
  if (!may_pass) {
    check(!reply.authenticated);
    check(reply.kind == HttpReply::Kind::Response);
    check(reply.body.find(kPairingCode) == std::string::npos);
    // Only /metrics may answer 2xx without the token (metrics_public is off here).
    check(reply.status >= 400 || phone_page);
  }
  if (reply.kind == HttpReply::Kind::Response) {
    const std::string head = responseHead(reply, parser.get().version() == 10 ? 0 : 1,
                                          reply.authenticated && parser.get().keep_alive());
    check(carriesSecurityHeaders(head));
    if (!reply.authenticated) check(head.find("\r\nConnection: close\r\n") != std::string::npos);
  } else if (reply.kind == HttpReply::Kind::Snapshot) {
    const HttpReply snap = h.handler->snapshotReply(std::nullopt, reply.head);
    check(carriesSecurityHeaders(responseHead(snap, 1, false)));
  }
  return 0;
}

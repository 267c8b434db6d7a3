#pragma once
// RequestHandler: the HTTP protocol logic of the output, without sockets (so it is unit
// tested without a network). It maps a request to a reply: a complete response (dashboard,
// JSON state, metrics, a JPEG), or an instruction to the session to stream a FrameHub
// stream as MJPEG, or to wait for the next frame of a stream (a snapshot when the latest
// frame is stale, e.g. because nobody watched the programme). Routes:
//   /  /index.html              the dashboard (embedded)
//   /stream.mjpg  /snapshot.jpg the programme
//   /cameras/ID/stream.mjpg  /cameras/ID/snapshot.jpg  /cameras/ID/thumbnail.jpg
//   /api/state  /metrics
//   POST /api/handhelds/ID/revoke   POST /api/operator (pin / wide / auto)   POST /api/enrol
//   POST /api/pairing/open (a pairing window)  /api/pairing/qr.svg (its URL as a QR code)
//   /handheld  /handheld/FILE  /handheld/ws   the phone page, its files and its WebSocket:
//                               public (no token; the WebSocket's sessions authenticate as
//                               handhelds in the editor), Host checked, an upgrade's Origin too
// Unknown path: 404; a method other than GET/HEAD: 405; max_viewers reached: 503.
// Access, in this order: a Host that names none of this editor's names or addresses: 421
// (DNS-rebinding defence); without the token (configured: from every peer, loopback too, by
// ?token=, Authorization: Bearer or the cookie the server sets from either; not configured:
// loopback peers only): 401; a state-changing request (any method but GET/HEAD) or a
// WebSocket upgrade whose Origin is not this server's scheme, an allowed host and the port:
// 403. A refused request's reply is marked unauthenticated and the session closes after it.
// Every response carries the security headers (securityHeaderLines()).
// Lifecycle: built by HttpServer (or a test); handle() may run on several threads at once;
// the callbacks are called on the HTTP threads.

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "roomcast/http/frame_hub.hpp"
#include "roomcast/http/http_stats.hpp"
#include "roomcast/http/prometheus_text.hpp"

namespace roomcast::http {

// The phone page's WebSocket (/handheld/ws) as the editor sees it. The link sends one binary
// message (one serialized Envelope; false when the session is gone or its queue full) or
// closes the session, from any thread; the handler gets every binary message and, once, why
// the session ended, on an HTTP thread.
struct WebSocketLink {
  std::function<bool(std::string message)> send;
  std::function<void(const std::string& reason)> close;
};
struct WebSocketHandler {
  std::function<void(const std::string& message)> on_message;
  std::function<void(const std::string& reason)> on_close;
};

// What the editor provides. Both run on an HTTP thread, so they must be thread-safe (e.g.
// copy a snapshot taken under the editor's lock); an exception gives a 500.
struct HttpCallbacks {
  std::function<nlohmann::json()> state;         // the /api/state document (an object)
  std::function<void(PrometheusText&)> metrics;  // appends the editor's roomcast_* metrics
  // Revokes a paired handheld (POST /api/handhelds/ID/revoke, the dashboard's button):
  // "" when done, else why not. Empty: the route answers 404.
  std::function<std::string(const std::string& id)> revoke_handheld;
  // The operator overrules the director (POST /api/operator, the dashboard's pin / wide /
  // auto buttons): the request's body and who sent it ("127.0.0.1:50122 (loopback)"), the
  // answer's status (200, or 400 / 404 / 409 with the reason) and JSON body. Empty: 404.
  struct ApiReply {
    int status = 200;
    nlohmann::json body;
  };
  using ApiHandler = std::function<ApiReply(const std::string& body, const std::string& who)>;
  ApiHandler operator_request;
  // Click-to-enrol (POST /api/enrol, a shift-click on a camera image): the same contract as
  // operator_request ({"camera", "x", "y"}; 200, or 400 / 404 / 409). Empty: 404.
  ApiHandler enrol_request;
  // Opens a pairing window (POST /api/pairing/open, the dashboard's button) for `who`: its
  // {open, code, expires_in_s}, null when the editor does not pair. Empty: the route is 404.
  std::function<nlohmann::json(const std::string& who)> open_pairing;
  // A WebSocket upgraded on /handheld/ws from `peer` ("address:port"): the handler of its
  // messages. Empty: the route answers 404.
  using WebSocketOpen =
      std::function<WebSocketHandler(WebSocketLink link, const std::string& peer)>;
  WebSocketOpen handheld_socket;
};

struct HttpRequest {
  std::string method;          // "GET", "HEAD", ...
  std::string target;          // "/cameras/cam1/stream.mjpg?token=..."
  std::string authorization;   // the Authorization header, if any
  std::string requested_with;  // the X-Requested-With header (required on POST)
  std::string host;            // the Host header ("" when absent: HTTP/1.0 tools)
  std::string origin;          // the Origin header, if any
  std::string cookie;          // the Cookie header(s), joined by "; "
  std::string upgrade;         // the Upgrade header ("websocket" for a WebSocket handshake)
  bool peer_loopback = true;   // the client connects from 127.0.0.0/8 or ::1
  std::string peer;            // "address:port" of the client, for the log
  std::string local_address;   // the address the client connected to ("127.0.0.1", "::1")
  int local_port = 0;          // ... and its port (0: unknown, the Origin's port is not checked)
  std::string body;            // the request's body (POST; bounded by the session)
};

struct HttpReply {
  enum class Kind {
    Response,   // send status/headers/body and keep the connection if the client wants
    Stream,     // send the MJPEG header, then every frame of `stream` (viewer holds a place)
    Snapshot,   // wait (bounded) for the next frame of `stream`, send it as image/jpeg
    WebSocket,  // accept the WebSocket upgrade and hand the connection to handheld_socket
  };
  Kind kind = Kind::Response;
  int status = 200;
  std::string content_type;
  std::string body;
  std::shared_ptr<const std::string> jpeg;  // body when serving a frame (not copied)
  std::vector<std::pair<std::string, std::string>> headers;
  std::string stream;
  std::unique_ptr<ViewerSlot> viewer;
  bool head = false;  // HEAD request: headers only
  // The request passed the Host and token checks (the session's connection then counts as
  // authenticated); false: the session sends the reply with Connection: close.
  bool authenticated = false;

  std::size_t bodySize() const { return jpeg ? jpeg->size() : body.size(); }
};

class RequestHandler {
 public:
  struct Options {
    std::string room_name = "room";
    std::vector<std::string> camera_ids;
    std::string token;                // empty: loopback peers need none, others are refused
    bool metrics_public = false;      // /metrics without the token (editor.metrics_public)
    double snapshot_max_age_s = 1.0;  // an older latest frame waits for a fresh one
    // The names and addresses a request's Host (and an Origin's host) may name, without
    // port; case does not matter. The address the connection arrived at is always allowed.
    // HttpServer::optionsFrom: the listen address, localhost / 127.0.0.1 / ::1 on a loopback
    // listener, editor.http_hosts.
    std::vector<std::string> allowed_hosts;
    bool https = false;  // the scheme an Origin must name: https, else http
  };

  RequestHandler(Options options, FrameHub& hub, std::shared_ptr<HttpStats> stats,
                 HttpCallbacks callbacks);

  HttpReply handle(const HttpRequest& request) const;

  // The reply a session sends for a Snapshot that got `frame` (or none in time).
  HttpReply snapshotReply(const std::optional<Frame>& frame, bool head) const;
  // The JSON document served at /api/state; without `authenticated` the pairing code
  // (pairing.code) is left out.
  nlohmann::json stateDocument(bool authenticated = true) const;
  // The name of the cookie that carries the token for a server on `local_port`
  // ("roomcast_token_8080": browsers share cookies between the ports of one host).
  static std::string cookieName(int local_port);
  std::string metricsText() const;
  const HttpCallbacks& callbacks() const { return callbacks_; }

 private:
  HttpReply route(const std::string& method, const std::string& path) const;
  // The routes after the access checks; `metrics_only`: read without the token
  // (metrics_public), so only the plain routes.
  HttpReply routeAuthenticated(const HttpRequest& request, const std::string& path,
                               bool metrics_only) const;
  HttpReply revokeReply(const HttpRequest& request, const std::string& id) const;
  HttpReply commandReply(const HttpRequest& request, const std::string& what,
                         const HttpCallbacks::ApiHandler& handler, const std::string& missing,
                         const std::function<void()>& refused) const;
  HttpReply operatorReply(const HttpRequest& request) const;
  HttpReply enrolReply(const HttpRequest& request) const;
  HttpReply pairingOpenReply(const HttpRequest& request) const;
  HttpReply handheldReply(const HttpRequest& request, const std::string& path) const;
  HttpReply pairingQrReply(const HttpRequest& request) const;
  // How `request` authenticated: "token" or "loopback, no token configured".
  std::string authName(const HttpRequest& request) const;
  HttpReply jpegReply(const std::string& stream, bool head) const;
  bool knownCamera(const std::string& id) const;
  enum class Auth { None, Query, Bearer, Cookie, Loopback, PublicMetrics };
  Auth authenticate(const HttpRequest& request) const;
  // Host (or an Origin's host) is one of allowed_hosts or the connection's local address.
  bool allowedHost(const std::string& host, const HttpRequest& request) const;
  bool allowedOrigin(const HttpRequest& request) const;
  HttpReply refused(int status, const std::string& body) const;

  Options options_;
  FrameHub& hub_;
  std::shared_ptr<HttpStats> stats_;
  HttpCallbacks callbacks_;
  std::string dashboard_csp_;  // the page's policy, with its inline script's hash
};

// The status line and headers of a Response reply (Content-Length of its body, the
// security headers, Connection keep-alive or close), ending with the blank line.
// `http_minor` is 0 or 1 as requested.
std::string responseHead(const HttpReply& reply, int http_minor, bool keep_alive);

// The headers every response carries, each line ending with CRLF: X-Content-Type-Options:
// nosniff, X-Frame-Options: DENY, Referrer-Policy: no-referrer (a token in the URL never
// leaves in a Referer) and Content-Security-Policy `csp` (default: frame-ancestors 'none').
std::string securityHeaderLines(const std::string& csp = {});
inline constexpr const char* kFrameAncestorsNone = "frame-ancestors 'none'";

// Host header "[::1]:8080" / "Name.local:80" / "10.0.0.2" -> host "::1" / "name.local" /
// "10.0.0.2" (lower case, no trailing dot) and port (0 when absent); false when malformed.
bool splitHostHeader(const std::string& value, std::string& host, int& port);

// A plain response with a text body.
HttpReply textReply(int status, const std::string& body,
                    const std::string& content_type = "text/plain; charset=utf-8");

}  // namespace roomcast::http

#include "roomcast/http/request_handler.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>

#include "roomcast/common/clock.hpp"
#include "roomcast/http/dashboard.hpp"
#include "roomcast/http/handheld_page.hpp"
#include "roomcast/http/mjpeg.hpp"
#include "roomcast/http/qr_svg.hpp"

namespace roomcast::http {

namespace {

const char* kNoStore = "no-store";

bool constantTimeEqual(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

// The value of `key` in a query string ("a=1&token=x"), without percent-decoding (tokens
// are plain ASCII).
std::string queryValue(const std::string& query, const std::string& key) {
  std::size_t pos = 0;
  while (pos <= query.size()) {
    const std::size_t end = std::min(query.find('&', pos), query.size());
    const std::string item = query.substr(pos, end - pos);
    const std::size_t eq = item.find('=');
    if (eq != std::string::npos && item.substr(0, eq) == key) return item.substr(eq + 1);
    pos = end + 1;
  }
  return {};
}

std::vector<std::string> splitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t pos = 1;
  while (pos <= path.size()) {
    const std::size_t end = std::min(path.find('/', pos), path.size());
    parts.push_back(path.substr(pos, end - pos));
    pos = end + 1;
  }
  return parts;
}

const char* reasonPhrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 409:
      return "Conflict";
    case 426:
      return "Upgrade Required";
    case 421:
      return "Misdirected Request";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    default:
      return "Unknown";
  }
}

// JSON text of a document that may hold bytes from the request (a revoked id, an editor's
// message quoting a camera name): invalid UTF-8 becomes U+FFFD instead of an exception that
// would escape the HTTP thread.
std::string jsonText(const nlohmann::json& document) {
  return document.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The value of cookie `name` in a Cookie header ("a=1; roomcast_token_8080=x").
std::string cookieValue(const std::string& header, const std::string& name) {
  std::size_t pos = 0;
  while (pos < header.size()) {
    std::size_t end = header.find(';', pos);
    if (end == std::string::npos) end = header.size();
    std::size_t start = pos;
    while (start < end && header[start] == ' ') ++start;
    const std::size_t eq = header.find('=', start);
    if (eq != std::string::npos && eq < end && header.compare(start, eq - start, name) == 0)
      return header.substr(eq + 1, end - eq - 1);
    pos = end + 1;
  }
  return {};
}

// The page's Content-Security-Policy: everything from this origin only, the one inline
// script by its SHA-256 (no other script runs, not even one injected into the page), inline
// styles (the page sets style attributes), no frames around it.
std::string dashboardPolicy() {
  const std::string_view page = dashboardHtml();
  std::string script_src = "'none'";
  const std::size_t open = page.find("<script>");
  const std::size_t close = page.find("</script>");
  if (open != std::string_view::npos && close != std::string_view::npos && close > open) {
    const std::string_view script = page.substr(open + 8, close - open - 8);
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int digest_size = 0;
    EVP_Digest(script.data(), script.size(), digest, &digest_size, EVP_sha256(), nullptr);
    unsigned char b64[4 * ((EVP_MAX_MD_SIZE + 2) / 3) + 1];
    const int n = EVP_EncodeBlock(b64, digest, static_cast<int>(digest_size));
    script_src = "'sha256-" + std::string(reinterpret_cast<const char*>(b64), n) + "'";
  }
  return "default-src 'self'; script-src " + script_src +
         "; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; "
         "object-src 'none'; base-uri 'none'; form-action 'self'; " +
         kFrameAncestorsNone;
}

// The phone page's policy: its own scripts and the engine's WebAssembly (compiling a module
// needs 'wasm-unsafe-eval'), its Web Worker, its WebSocket (connect-src 'self' covers wss:
// to the same host), the camera's stream in a <video>, no frames around it.
constexpr const char* kHandheldPolicy =
    "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; worker-src 'self'; "
    "connect-src 'self'; img-src 'self' data:; media-src 'self' blob: mediastream:; "
    "style-src 'self' 'unsafe-inline'; object-src 'none'; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'";

bool isHandheldPath(const std::string& path) {
  return path == "/handheld" || path.rfind("/handheld/", 0) == 0;
}

HttpReply methodNotAllowed() {
  HttpReply reply = textReply(405, "405 method not allowed: use GET or HEAD\n");
  reply.headers.emplace_back("Allow", "GET, HEAD");
  return reply;
}

}  // namespace

HttpReply textReply(int status, const std::string& body, const std::string& content_type) {
  HttpReply reply;
  reply.status = status;
  reply.content_type = content_type;
  reply.body = body;
  reply.headers.emplace_back("Cache-Control", kNoStore);
  return reply;
}

std::string securityHeaderLines(const std::string& csp) {
  return std::string(
             "X-Content-Type-Options: nosniff\r\n"
             "X-Frame-Options: DENY\r\n"
             "Referrer-Policy: no-referrer\r\n"
             "Content-Security-Policy: ") +
         (csp.empty() ? kFrameAncestorsNone : csp) + "\r\n";
}

bool splitHostHeader(const std::string& value, std::string& host, int& port) {
  host.clear();
  port = 0;
  std::string rest;
  if (!value.empty() && value[0] == '[') {
    const std::size_t close = value.find(']');
    if (close == std::string::npos) return false;
    host = value.substr(1, close - 1);
    rest = value.substr(close + 1);
    if (host.empty() || host.find_first_not_of("0123456789abcdefABCDEF:.") != std::string::npos)
      return false;
  } else {
    const std::size_t colon = value.find(':');
    host = value.substr(0, colon);
    rest = colon == std::string::npos ? std::string() : value.substr(colon);
    if (host.empty() || host.find_first_not_of(
                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-_") !=
                            std::string::npos)
      return false;
  }
  if (!rest.empty()) {
    if (rest[0] != ':' || rest.size() < 2 || rest.size() > 6 ||
        rest.find_first_not_of("0123456789", 1) != std::string::npos)
      return false;
    port = std::stoi(rest.substr(1));
    if (port < 1 || port > 65535) return false;
  }
  host = lower(host);
  if (host.size() > 1 && host.back() == '.') host.pop_back();
  return true;
}

std::string responseHead(const HttpReply& reply, int http_minor, bool keep_alive) {
  std::string head = "HTTP/1." + std::to_string(http_minor) + " " + std::to_string(reply.status) +
                     " " + reasonPhrase(reply.status) + "\r\n";
  if (!reply.content_type.empty()) head += "Content-Type: " + reply.content_type + "\r\n";
  head += "Content-Length: " + std::to_string(reply.bodySize()) + "\r\n";
  std::string csp;
  for (const auto& [name, value] : reply.headers) {
    if (name == "Content-Security-Policy") {
      csp = value;
      continue;
    }
    head += name + ": " + value + "\r\n";
  }
  head += securityHeaderLines(csp);
  head += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  head += "\r\n";
  return head;
}

RequestHandler::RequestHandler(Options options, FrameHub& hub, std::shared_ptr<HttpStats> stats,
                               HttpCallbacks callbacks)
    : options_(std::move(options)),
      hub_(hub),
      stats_(std::move(stats)),
      callbacks_(std::move(callbacks)),
      dashboard_csp_(dashboardPolicy()) {
  for (auto& host : options_.allowed_hosts) {
    host = lower(host);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']')
      host = host.substr(1, host.size() - 2);
  }
}

std::string RequestHandler::cookieName(int local_port) {
  return "roomcast_token_" + std::to_string(local_port);
}

bool RequestHandler::knownCamera(const std::string& id) const {
  return std::find(options_.camera_ids.begin(), options_.camera_ids.end(), id) !=
         options_.camera_ids.end();
}

RequestHandler::Auth RequestHandler::authenticate(const HttpRequest& request) const {
  if (options_.token.empty()) return request.peer_loopback ? Auth::Loopback : Auth::None;
  const std::string bearer = "Bearer ";
  if (request.authorization.rfind(bearer, 0) == 0 &&
      constantTimeEqual(request.authorization.substr(bearer.size()), options_.token))
    return Auth::Bearer;
  if (const std::size_t q = request.target.find('?');
      q != std::string::npos &&
      constantTimeEqual(queryValue(request.target.substr(q + 1), "token"), options_.token))
    return Auth::Query;
  if (!request.cookie.empty() &&
      constantTimeEqual(cookieValue(request.cookie, cookieName(request.local_port)),
                        options_.token))
    return Auth::Cookie;
  if (options_.metrics_public && request.target.substr(0, request.target.find('?')) == "/metrics")
    return Auth::PublicMetrics;
  return Auth::None;
}

bool RequestHandler::allowedHost(const std::string& host, const HttpRequest& request) const {
  if (!request.local_address.empty() && host == lower(request.local_address)) return true;
  return std::find(options_.allowed_hosts.begin(), options_.allowed_hosts.end(), host) !=
         options_.allowed_hosts.end();
}

// An Origin names a scheme, a host and a port: all three must be this server's (a page on
// another port of the same host is another site to the browser's CORS, not to SameSite).
bool RequestHandler::allowedOrigin(const HttpRequest& request) const {
  if (request.origin.empty()) return true;  // not a browser, or a same-origin GET
  const std::string scheme = options_.https ? "https://" : "http://";
  if (lower(request.origin).rfind(scheme, 0) != 0) return false;
  std::string host;
  int port = 0;
  if (!splitHostHeader(request.origin.substr(scheme.size()), host, port)) return false;
  if (port == 0) port = options_.https ? 443 : 80;
  if (request.local_port != 0 && port != request.local_port) return false;
  return allowedHost(host, request);
}

HttpReply RequestHandler::refused(int status, const std::string& body) const {
  HttpReply reply = textReply(status, body);
  reply.authenticated = false;
  return reply;
}

HttpReply RequestHandler::handle(const HttpRequest& request) const {
  if (request.target.empty() || request.target[0] != '/') {
    return refused(400, "400 bad request: the target must be an absolute path\n");
  }
  const std::string path = request.target.substr(0, request.target.find('?'));
  if (!request.host.empty()) {
    std::string host;
    int port = 0;
    if (!splitHostHeader(request.host, host, port) || !allowedHost(host, request)) {
      stats_->countHostRefused();
      return refused(421,
                     "421 misdirected request: this editor does not answer to that Host (add "
                     "the name to editor.http_hosts)\n");
    }
  }
  // The phone page is public (a phone that scanned the pairing code has no token): its files
  // are static, and its WebSocket authenticates each session with the handheld's own
  // challenge-response in the editor. The Host check above holds; an upgrade's Origin too.
  if (isHandheldPath(path)) return handheldReply(request, path);
  const Auth auth = authenticate(request);
  if (auth == Auth::None) {
    if (path == "/api/operator") stats_->countOperatorRefused();
    stats_->countUnauthorized();
    HttpReply reply =
        refused(401, options_.token.empty()
                         ? "401 unauthorized: no editor.http_token_file, so only loopback clients\n"
                         : "401 unauthorized: add ?token=... (editor.http_token_file)\n");
    reply.headers.emplace_back("WWW-Authenticate", "Bearer");
    return reply;
  }
  const bool state_changing = (request.method != "GET" && request.method != "HEAD") ||
                              lower(request.upgrade) == "websocket";
  if (state_changing && !allowedOrigin(request)) {
    if (path == "/api/operator") stats_->countOperatorRefused();
    stats_->countOriginRefused();
    return refused(403, "403 forbidden: the request's Origin is not this dashboard\n");
  }
  HttpReply reply = routeAuthenticated(request, path, auth == Auth::PublicMetrics);
  // /metrics read without the token (metrics_public) does not make the connection trusted.
  reply.authenticated = auth != Auth::PublicMetrics;
  const bool has_cookie =
      !request.cookie.empty() &&
      constantTimeEqual(cookieValue(request.cookie, cookieName(request.local_port)),
                        options_.token);
  if ((auth == Auth::Query || auth == Auth::Bearer) && !has_cookie) {
    // The dashboard opened with ?token= (or a Bearer client): its fetches and <img> streams
    // then carry the cookie; HttpOnly keeps it from scripts, SameSite=Strict from other sites.
    reply.headers.emplace_back("Set-Cookie", cookieName(request.local_port) + "=" + options_.token +
                                                 "; Path=/; HttpOnly; SameSite=Strict" +
                                                 (options_.https ? "; Secure" : ""));
  }
  return reply;
}

HttpReply RequestHandler::routeAuthenticated(const HttpRequest& request, const std::string& path,
                                             bool metrics_only) const {
  if (metrics_only) return route(request.method, path);
  if (path == "/api/operator") return operatorReply(request);
  if (path == "/api/enrol") return enrolReply(request);
  if (path == "/api/pairing/open") return pairingOpenReply(request);
  if (path == "/api/pairing/qr.svg") return pairingQrReply(request);
  if (const auto parts = splitPath(path);
      parts.size() == 4 && parts[0] == "api" && parts[1] == "handhelds" && parts[3] == "revoke")
    return revokeReply(request, parts[2]);
  HttpReply reply = route(request.method, path);
  if (request.method == "HEAD") {
    reply.head = true;
    if (reply.kind != HttpReply::Kind::Response) {
      // A HEAD on a stream answers with the stream's headers and holds no viewer place.
      const bool mjpeg = reply.kind == HttpReply::Kind::Stream;
      reply = textReply(200, "");
      reply.head = true;
      reply.content_type = mjpeg
                               ? std::string("multipart/x-mixed-replace;boundary=") + kMjpegBoundary
                               : "image/jpeg";
    }
  }
  return reply;
}

HttpReply RequestHandler::route(const std::string& method, const std::string& path) const {
  const bool read_method = method == "GET" || method == "HEAD";
  const auto parts = splitPath(path);
  // Every known path answers 405 to other methods; anything else is 404.

  if (path == "/" || path == "/index.html") {
    if (!read_method) return methodNotAllowed();
    HttpReply reply = textReply(200, std::string(dashboardHtml()), "text/html; charset=utf-8");
    reply.headers.emplace_back("Content-Security-Policy", dashboard_csp_);
    return reply;
  }
  if (path == "/stream.mjpg" ||
      (parts.size() == 3 && parts[0] == "cameras" && parts[2] == "stream.mjpg")) {
    if (parts.size() == 3 && !knownCamera(parts[1])) {
      return textReply(404, "404 no camera '" + parts[1] + "' in this room\n");
    }
    if (!read_method) return methodNotAllowed();
    const std::string stream = parts.size() == 3 ? cameraStream(parts[1]) : kProgrammeStream;
    HttpReply reply;
    reply.kind = HttpReply::Kind::Stream;
    reply.stream = stream;
    if (method == "GET") {
      reply.viewer = stats_->tryAcquireViewer(stream);
      if (!reply.viewer) {
        HttpReply busy = textReply(503, "503 too many viewers (output.max_viewers = " +
                                            std::to_string(stats_->maxViewers()) + ")\n");
        busy.headers.emplace_back("Retry-After", "5");
        return busy;
      }
    }
    return reply;
  }
  if (path == "/snapshot.jpg") {
    if (!read_method) return methodNotAllowed();
    return jpegReply(kProgrammeStream, method == "HEAD");
  }
  if (parts.size() == 3 && parts[0] == "cameras" &&
      (parts[2] == "snapshot.jpg" || parts[2] == "thumbnail.jpg")) {
    if (!knownCamera(parts[1])) {
      return textReply(404, "404 no camera '" + parts[1] + "' in this room\n");
    }
    if (!read_method) return methodNotAllowed();
    if (parts[2] == "snapshot.jpg") {
      return jpegReply(cameraStream(parts[1]), method == "HEAD");
    }
    // Thumbnails arrive from the workers a few times a second whoever watches: serve the
    // latest one, however old (the state's http.streams tells its age).
    const auto frame = hub_.latest(thumbnailStream(parts[1]));
    if (!frame) return textReply(503, "503 no thumbnail from " + parts[1] + " yet\n");
    HttpReply reply = textReply(200, "", "image/jpeg");
    reply.jpeg = frame->jpeg;
    return reply;
  }
  if (path == "/api/state") {
    if (!read_method) return methodNotAllowed();
    try {
      return textReply(200, jsonText(stateDocument()), "application/json");
    } catch (const std::exception& e) {
      return textReply(500, std::string("500 state unavailable: ") + e.what() + "\n");
    }
  }
  if (path == "/metrics") {
    if (!read_method) return methodNotAllowed();
    try {
      return textReply(200, metricsText(), "text/plain; version=0.0.4; charset=utf-8");
    } catch (const std::exception& e) {
      return textReply(500, std::string("500 metrics unavailable: ") + e.what() + "\n");
    }
  }
  return textReply(404, "404 not found: " + path + "\n");
}

// /handheld (the page), /handheld/FILE (its scripts and the engine), /handheld/ws (the
// WebSocket). Served without the token; the connection stays unauthenticated (closed after
// the answer, still under the caps before authentication), the WebSocket leaves for its own
// session.
HttpReply RequestHandler::handheldReply(const HttpRequest& request, const std::string& path) const {
  const bool read_method = request.method == "GET" || request.method == "HEAD";
  if (path == "/handheld/ws") {
    if (!callbacks_.handheld_socket) return refused(404, "404 this editor has no phone page\n");
    if (lower(request.upgrade) != "websocket" || request.method != "GET") {
      HttpReply reply = refused(426, "426 upgrade required: /handheld/ws is a WebSocket\n");
      reply.headers.emplace_back("Upgrade", "websocket");
      return reply;
    }
    if (!allowedOrigin(request)) {
      stats_->countOriginRefused();
      return refused(403, "403 forbidden: the WebSocket's Origin is not this editor\n");
    }
    HttpReply reply;
    reply.kind = HttpReply::Kind::WebSocket;
    reply.status = 101;
    reply.authenticated = false;
    return reply;
  }
  if (!read_method) {
    HttpReply reply = methodNotAllowed();
    reply.authenticated = false;
    return reply;
  }
  std::string name = path == "/handheld" || path == "/handheld/" ? "index.html" : path.substr(10);
  const auto file = handheldFile(name);
  if (!file) {
    if (name.rfind("roomcast_motion", 0) == 0 && !handheldEngineBuilt())
      return refused(404,
                     "404 this editor was built without emscripten: the motion engine's "
                     "WebAssembly is missing (apt-get install emscripten, rebuild)\n");
    return refused(404, "404 not found: " + path + "\n");
  }
  HttpReply reply = textReply(200, std::string(file->bytes), file->content_type);
  reply.headers.emplace_back("Content-Security-Policy", kHandheldPolicy);
  reply.head = request.method == "HEAD";
  reply.authenticated = false;
  return reply;
}

// POST /api/handhelds/ID/revoke. The only request that changes something, so it asks for a
// header a browser sends across origins only after a CORS preflight this server never
// approves: another site's page cannot revoke a device through a visitor's browser (a form
// POST carries no such header). Off loopback the token is required as for every path.
HttpReply RequestHandler::revokeReply(const HttpRequest& request, const std::string& id) const {
  if (request.method != "POST") {
    HttpReply reply = textReply(405, "405 method not allowed: use POST\n");
    reply.headers.emplace_back("Allow", "POST");
    return reply;
  }
  if (request.requested_with != "roomcast")
    return textReply(403, "403 forbidden: a revoke needs the header X-Requested-With: roomcast\n");
  if (!callbacks_.revoke_handheld)
    return textReply(404, "404 this editor does not pair handhelds\n");
  std::string error;
  try {
    error = callbacks_.revoke_handheld(id);
  } catch (const std::exception& e) {
    return textReply(500, std::string("500 revoke failed: ") + e.what() + "\n");
  }
  if (!error.empty())
    return textReply(404, jsonText({{"revoked", false}, {"id", id}, {"error", error}}),
                     "application/json");
  return textReply(200, jsonText({{"revoked", true}, {"id", id}}), "application/json");
}

// POST /api/pairing/open: the dashboard's "open pairing" button. Guarded like the revoke;
// the answer carries the code (only an authorized client gets here).
HttpReply RequestHandler::pairingOpenReply(const HttpRequest& request) const {
  if (request.method != "POST") {
    HttpReply reply = textReply(405, "405 method not allowed: use POST\n");
    reply.headers.emplace_back("Allow", "POST");
    return reply;
  }
  if (request.requested_with != "roomcast")
    return textReply(403,
                     "403 forbidden: opening pairing needs the header X-Requested-With: "
                     "roomcast\n");
  nlohmann::json window;
  if (callbacks_.open_pairing)
    window = callbacks_.open_pairing((request.peer.empty() ? std::string("?") : request.peer) +
                                     " (" + authName(request) + ")");
  if (window.is_null()) return textReply(404, "404 this editor does not pair handhelds\n");
  return textReply(200, jsonText(window), "application/json");
}

// GET /api/pairing/qr.svg: the pairing URL of the open window (the state's pairing.url,
// editor.public_url + /handheld#code=CODE) as a QR code for a phone's camera. Behind the
// token like the code itself; 404 while pairing is closed or without editor.public_url.
HttpReply RequestHandler::pairingQrReply(const HttpRequest& request) const {
  if (request.method != "GET" && request.method != "HEAD") return methodNotAllowed();
  nlohmann::json state;
  try {
    state = stateDocument(true);
  } catch (const std::exception& e) {
    return textReply(500, std::string("500 state unavailable: ") + e.what() + "\n");
  }
  const nlohmann::json pairing = state.value("pairing", nlohmann::json::object());
  if (!pairing.is_object() || !pairing.value("open", false))
    return textReply(404, "404 pairing is closed: open a pairing window first\n");
  const std::string url = pairing.value("url", std::string());
  if (url.empty())
    return textReply(404,
                     "404 no pairing URL: set editor.public_url (the address phones reach this "
                     "port at)\n");
  const std::string svg = qrSvg(url);
  if (svg.empty()) return textReply(500, "500 the pairing URL is too long for a QR code\n");
  HttpReply reply = textReply(200, svg, "image/svg+xml");
  reply.head = request.method == "HEAD";
  return reply;
}

std::string RequestHandler::authName(const HttpRequest&) const {
  return options_.token.empty() ? "loopback, no token configured" : "token";
}

// A command the dashboard POSTs (the token and the Origin were checked before): POST only and
// the X-Requested-With header, then `handler` with the body and who sent it. `refused` counts a
// request refused here; `what` names the command in the replies.
HttpReply RequestHandler::commandReply(const HttpRequest& request, const std::string& what,
                                       const HttpCallbacks::ApiHandler& handler,
                                       const std::string& missing,
                                       const std::function<void()>& refused) const {
  if (request.method != "POST") {
    if (refused) refused();
    HttpReply reply =
        textReply(405, "405 method not allowed: use POST (the state is in /api/state)\n");
    reply.headers.emplace_back("Allow", "POST");
    return reply;
  }
  if (request.requested_with != "roomcast") {
    if (refused) refused();
    return textReply(403, "403 forbidden: an " + what +
                              " request needs the header X-Requested-With: roomcast\n");
  }
  if (!handler) return textReply(404, "404 " + missing + "\n");
  HttpCallbacks::ApiReply answer;
  try {
    answer = handler(request.body, (request.peer.empty() ? std::string("?") : request.peer) + " (" +
                                       authName(request) + ")");
  } catch (const std::exception& e) {
    return textReply(500, "500 " + what + " request failed: " + e.what() + "\n");
  }
  return textReply(answer.status, jsonText(answer.body), "application/json");
}

// POST /api/operator: pin a camera, the wide shot, back to automatic.
HttpReply RequestHandler::operatorReply(const HttpRequest& request) const {
  return commandReply(request, "operator", callbacks_.operator_request,
                      "this editor has no director", [this] { stats_->countOperatorRefused(); });
}

// POST /api/enrol: click-to-enrol.
HttpReply RequestHandler::enrolReply(const HttpRequest& request) const {
  return commandReply(request, "enrolment", callbacks_.enrol_request, "this editor does not enrol",
                      {});
}

HttpReply RequestHandler::jpegReply(const std::string& stream, bool head) const {
  const auto frame = hub_.latest(stream);
  const auto max_age_us = static_cast<std::int64_t>(options_.snapshot_max_age_s * 1e6);
  if (frame && monotonicUs() - frame->publish_time_us <= max_age_us) {
    return snapshotReply(frame, head);
  }
  // Stale or none: nobody may be consuming the stream, so the editor produces nothing.
  // The session subscribes (which asks for frames) and waits for the next one.
  HttpReply reply;
  reply.kind = HttpReply::Kind::Snapshot;
  reply.stream = stream;
  return reply;
}

HttpReply RequestHandler::snapshotReply(const std::optional<Frame>& frame, bool head) const {
  if (!frame) {
    HttpReply reply = textReply(503, "503 no frame arrived in time\n");
    reply.headers.emplace_back("Retry-After", "1");
    reply.head = head;
    return reply;
  }
  HttpReply reply = textReply(200, "", "image/jpeg");
  reply.jpeg = frame->jpeg;
  reply.head = head;
  return reply;
}

nlohmann::json RequestHandler::stateDocument(bool authenticated) const {
  nlohmann::json state = callbacks_.state ? callbacks_.state() : nlohmann::json::object();
  if (!state.is_object()) state = nlohmann::json{{"editor", state}};
  // The pairing code lets a device pair: only a dashboard that proved the token sees it.
  if (!authenticated && state.contains("pairing") && state["pairing"].is_object()) {
    state["pairing"].erase("code");
    state["pairing"].erase("url");  // it carries the code
  }
  if (!state.contains("room")) state["room"] = options_.room_name;
  if (!state.contains("viewers")) state["viewers"] = stats_->viewers();

  nlohmann::json http = nlohmann::json::object();
  http["viewers"] = stats_->viewers();
  http["max_viewers"] = stats_->maxViewers();
  http["operator_refused"] = stats_->operatorRefused();
  http["refused"] = {{"host", stats_->hostRefused()},
                     {"origin", stats_->originRefused()},
                     {"unauthorized", stats_->unauthorized()}};
  http["unauthenticated_connections"] = stats_->unauthenticatedConnections();
  http["unauthenticated_closed"] = {{"cap", stats_->unauthenticatedEvicted()},
                                    {"header_timeout", stats_->headerTimeouts()}};
  http["viewers_by_stream"] = nlohmann::json::object();
  for (const auto& [stream, count] : stats_->viewersByStream()) {
    http["viewers_by_stream"][stream] = count;
  }
  http["streams"] = nlohmann::json::object();
  const std::int64_t now = monotonicUs();
  for (const auto& info : hub_.streams()) {
    nlohmann::json s;
    s["frames"] = info.frames;
    s["consumers"] = info.consumers;
    s["age_ms"] = info.latest_publish_time_us == 0
                      ? nlohmann::json(nullptr)
                      : nlohmann::json((now - info.latest_publish_time_us) / 1000);
    http["streams"][info.name] = s;
  }
  state["http"] = http;
  return state;
}

std::string RequestHandler::metricsText() const {
  PrometheusText text;
  if (callbacks_.metrics) callbacks_.metrics(text);
  stats_->appendMetrics(text);
  for (const auto& info : hub_.streams()) {
    text.counter("roomcast_hub_frames_published_total", "frames published into the frame hub",
                 static_cast<double>(info.frames), {{"stream", info.name}});
  }
  for (const auto& info : hub_.streams()) {
    text.gauge("roomcast_hub_consumers", "consumers of a stream (viewers, recorder)",
               info.consumers, {{"stream", info.name}});
  }
  return text.str();
}

}  // namespace roomcast::http

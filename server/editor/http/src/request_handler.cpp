#include "roomcast/http/request_handler.hpp"

#include <algorithm>

#include "roomcast/common/clock.hpp"
#include "roomcast/http/dashboard.hpp"
#include "roomcast/http/mjpeg.hpp"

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

std::string responseHead(const HttpReply& reply, int http_minor, bool keep_alive) {
  std::string head = "HTTP/1." + std::to_string(http_minor) + " " + std::to_string(reply.status) +
                     " " + reasonPhrase(reply.status) + "\r\n";
  if (!reply.content_type.empty()) head += "Content-Type: " + reply.content_type + "\r\n";
  head += "Content-Length: " + std::to_string(reply.bodySize()) + "\r\n";
  for (const auto& [name, value] : reply.headers) head += name + ": " + value + "\r\n";
  head += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  head += "\r\n";
  return head;
}

RequestHandler::RequestHandler(Options options, FrameHub& hub, std::shared_ptr<HttpStats> stats,
                               HttpCallbacks callbacks)
    : options_(std::move(options)),
      hub_(hub),
      stats_(std::move(stats)),
      callbacks_(std::move(callbacks)) {}

bool RequestHandler::knownCamera(const std::string& id) const {
  return std::find(options_.camera_ids.begin(), options_.camera_ids.end(), id) !=
         options_.camera_ids.end();
}

bool RequestHandler::authorized(const HttpRequest& request) const {
  if (options_.token.empty() || request.peer_loopback) return true;
  if (options_.metrics_public && request.target.substr(0, request.target.find('?')) == "/metrics")
    return true;
  const std::string bearer = "Bearer ";
  if (request.authorization.rfind(bearer, 0) == 0 &&
      constantTimeEqual(request.authorization.substr(bearer.size()), options_.token)) {
    return true;
  }
  const std::size_t q = request.target.find('?');
  if (q == std::string::npos) return false;
  return constantTimeEqual(queryValue(request.target.substr(q + 1), "token"), options_.token);
}

HttpReply RequestHandler::handle(const HttpRequest& request) const {
  if (request.target.empty() || request.target[0] != '/') {
    return textReply(400, "400 bad request: the target must be an absolute path\n");
  }
  const std::string path = request.target.substr(0, request.target.find('?'));
  if (!authorized(request)) {
    if (path == "/api/operator") stats_->countOperatorRefused();
    HttpReply reply = textReply(401, "401 unauthorized: add ?token=... (editor.http_token_file)\n");
    reply.headers.emplace_back("WWW-Authenticate", "Bearer");
    return reply;
  }
  if (path == "/api/operator") return operatorReply(request);
  if (path == "/api/pairing/open") return pairingOpenReply(request);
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
      return textReply(200, stateDocument().dump(), "application/json");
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
    return textReply(404, nlohmann::json{{"revoked", false}, {"id", id}, {"error", error}}.dump(),
                     "application/json");
  return textReply(200, nlohmann::json{{"revoked", true}, {"id", id}}.dump(), "application/json");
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
  return textReply(200, window.dump(), "application/json");
}

std::string RequestHandler::authName(const HttpRequest& request) const {
  if (options_.token.empty())
    return request.peer_loopback ? "loopback, no token configured" : "no token configured";
  return request.peer_loopback ? "loopback" : "token";
}

// POST /api/operator: pin a camera, the wide shot, back to automatic. Guarded like the
// revoke: POST only, the X-Requested-With header, the token off loopback (checked first).
HttpReply RequestHandler::operatorReply(const HttpRequest& request) const {
  if (request.method != "POST") {
    stats_->countOperatorRefused();
    HttpReply reply =
        textReply(405, "405 method not allowed: use POST (the state is in /api/state)\n");
    reply.headers.emplace_back("Allow", "POST");
    return reply;
  }
  if (request.requested_with != "roomcast") {
    stats_->countOperatorRefused();
    return textReply(403,
                     "403 forbidden: an operator request needs the header X-Requested-With: "
                     "roomcast\n");
  }
  if (!callbacks_.operator_request) return textReply(404, "404 this editor has no director\n");
  HttpCallbacks::ApiReply answer;
  try {
    answer = callbacks_.operator_request(
        request.body,
        (request.peer.empty() ? std::string("?") : request.peer) + " (" + authName(request) + ")");
  } catch (const std::exception& e) {
    return textReply(500, std::string("500 operator request failed: ") + e.what() + "\n");
  }
  return textReply(answer.status, answer.body.dump(), "application/json");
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

nlohmann::json RequestHandler::stateDocument() const {
  nlohmann::json state = callbacks_.state ? callbacks_.state() : nlohmann::json::object();
  if (!state.is_object()) state = nlohmann::json{{"editor", state}};
  if (!state.contains("room")) state["room"] = options_.room_name;
  if (!state.contains("viewers")) state["viewers"] = stats_->viewers();

  nlohmann::json http = nlohmann::json::object();
  http["viewers"] = stats_->viewers();
  http["max_viewers"] = stats_->maxViewers();
  http["operator_refused"] = stats_->operatorRefused();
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

#include "roomcast/editor_app/editor_app.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/input/pointer_injector.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"

namespace roomcast::editor_app {

namespace asio = boost::asio;

EditorApp::EditorApp(RoomConfig room, Options options)
    : room_(std::move(room)),
      options_(std::move(options)),
      clock_(options_.clock ? options_.clock : editor::EditorClock(&editor::EditorTime::now)) {
  models_ = loadTargetModels(room_, options_.models_file, options_.enrol_seed);
  if (models_.models.empty())
    spdlog::warn(
        "No target models for room {} ({}): workers will not track until tracker.models "
        "names a file written by roomcast-enroll",
        room_.name, models_.origin);
  else {
    std::string views;
    for (const auto& m : models_.models) views += (views.empty() ? "" : ", ") + m.view();
    spdlog::info("Target models {} from {}", views, models_.origin);
  }
  const std::string kind = options_.injector.empty() ? room_.mouse.injector : options_.injector;
  auto injector = input::makeInjector(kind);
  if (!injector)
    throw std::runtime_error("mouse.injector: cannot open the '" + kind + "' pointer injector");
  mouse_ = std::make_unique<input::MouseService>(
      input::MouseService::Params::fromConfig(room_.mouse), std::move(injector));

  editor::EditorOutputs out;
  out.programme = [this](const editor::ProgrammeFrame& f) {
    hub_.publish(http::kProgrammeStream, f.jpeg, f.capture_time_us);
    if (encoder_) encoder_->offer(f.jpeg, f.pixels, f.capture_time_us);  // queues, never blocks
    const std::int64_t out_us = clock_().wall_us;
    latency_.observe(static_cast<double>(out_us - f.capture_time_us) * 1e-6);
    programme_frames_.fetch_add(1);
    if (options_.on_programme) options_.on_programme(f, out_us);
    return out_us;
  };
  out.report = options_.on_report;
  out.camera_full = [this](const std::string& cam, const editor::JpegFrame& f) {
    hub_.publish(http::cameraStream(cam), f.jpeg, f.capture_time_us);
  };
  out.camera_thumbnail = [this](const std::string& cam, const editor::JpegFrame& f) {
    hub_.publish(http::thumbnailStream(cam), f.jpeg, f.capture_time_us);
  };
  out.viewers = [this](const std::string& cam) { return hub_.consumers(http::cameraStream(cam)); };
  out.enrolled = [this](const std::vector<v1::TargetModel>& models) { saveEnrolled(models); };
  out.learnt_models = [this](const std::string& cam, const std::vector<v1::TargetModel>& learnt) {
    saveLearntModels(cam, learnt);
  };
  editor::EditorAuth auth;
  if (!options_.secret_file.empty()) {
    room_.editor.secret_file = options_.secret_file;
    room_.editor.secret_file_where = "--secret-file";
  }
  if (!options_.room_secret.empty()) {
    auth.room_secret = options_.room_secret;
  } else if (!room_.editor.secret_file.empty()) {
    try {
      auth.room_secret = readSecretFile(room_.editor.secret_file);
    } catch (const std::exception& e) {
      throw std::runtime_error(room_.editor.secret_file_where + ": " + e.what());
    }
    spdlog::info("Workers must prove the room secret of {}", room_.editor.secret_file);
  } else if (!isLoopbackHost(room_.editor.listen_host)) {
    throw std::runtime_error(fmt::format(
        "{}: editor.listen {} is not a loopback address: set editor.secret_file (a key of 16 "
        "bytes or more, mode 0600) so that only the room's workers can connect",
        room_.file, room_.editor.listen_host));
  } else {
    spdlog::warn(
        "No room secret (editor.secret_file): workers on this machine connect without "
        "authentication (allowed on the loopback editor.listen {} only)",
        room_.editor.listen_host);
  }
  setUpTls();
  const std::string devices_path = !options_.devices_file.empty() ? options_.devices_file
                                   : !room_.editor.devices_file.empty()
                                       ? room_.editor.devices_file
                                       : editor::PairedDevices::defaultPath();
  devices_ = std::make_unique<editor::PairedDevices>(devices_path);
  if (auto err = devices_->load(); !err.empty())
    throw std::runtime_error("editor.devices_file " + err);
  spdlog::info("{} paired handhelds in {}", devices_->list().size(), devices_path);
  auth.devices = devices_.get();
  core_ = std::make_unique<editor::EditorCore>(room_, models_.models, std::move(out), mouse_.get(),
                                               std::move(auth));
  if (!models_.per_camera.empty()) core_->setCameraTargetModels(models_.per_camera);
  if (!models_.learnt.empty()) core_->setLearntModels(models_.learnt);

  // Viewers come and go on HTTP threads: hand the change to the io thread, where the core
  // turns it into StreamControl.
  hub_.setConsumersObserver([this](const std::string& stream, int) {
    if (stream == http::kProgrammeStream) return;
    asio::post(io_, [this] { core_->viewersChanged(clock_()); });
  });
}

void EditorApp::saveLearntModels(const std::string& camera,
                                 const std::vector<v1::TargetModel>& learnt) {
  const std::string path = learntModelPath(models_.file, camera);
  if (path.empty()) {
    spdlog::info(
        "Camera {}: its learnt models are not saved (the room names no tracker.models "
        "file); it learns them again after a restart",
        camera);
    return;
  }
  std::vector<tracking::TargetModel> models;
  for (const auto& m : learnt) {
    tracking::TargetModel t;
    if (tracking::fromProto(m, t)) models.push_back(std::move(t));
  }
  try {
    tracking::saveModelFile(path, models);
    spdlog::info("Camera {}: wrote its {} learnt models to {}", camera, models.size(), path);
  } catch (const std::exception& e) {
    spdlog::error("Camera {}: {}; its learnt models are used but not saved", camera, e.what());
  }
}

void EditorApp::saveEnrolled(const std::vector<v1::TargetModel>& enrolled) {
  if (models_.file.empty()) {
    spdlog::info(
        "The dashboard's enrolment is not saved (the room names no tracker.models "
        "file); the room's models come back after a restart");
    return;
  }
  std::vector<tracking::TargetModel> models;
  for (const auto& m : enrolled) {
    tracking::TargetModel t;
    if (tracking::fromProto(m, t)) models.push_back(std::move(t));
  }
  try {
    tracking::saveModelFile(models_.file, models);
    // Yesterday's lecturer's learnt models go with him.
    for (const auto& c : room_.cameras)
      std::filesystem::remove(learntModelPath(models_.file, c.id));
    spdlog::info(
        "Wrote today's lecturer's {} target models to {} (the cameras' learnt models "
        "removed)",
        models.size(), models_.file);
  } catch (const std::exception& e) {
    spdlog::error("Enrolment: {}; the models are used but not saved", e.what());
  }
}

void EditorApp::setUpTls() {
  const EditorSection& e = room_.editor;
  if (e.tls_cert_file.empty()) return;
  try {
    char host[256] = "roomcast-editor";
    if (::gethostname(host, sizeof host - 1) != 0)
      std::snprintf(host, sizeof host, "roomcast-editor");
    // Names for clients that check the name instead of pinning: this host, loopback, and the
    // addresses the editor listens on when they are specific.
    std::vector<std::string> names{host, "localhost", "127.0.0.1", "::1"};
    for (const auto& h : {e.listen_host, e.http_host})
      if (h != "0.0.0.0" && h != "::" && std::find(names.begin(), names.end(), h) == names.end())
        names.push_back(h);
    if (e.tls_create && ensureSelfSignedCertificate(e.tls_cert_file, e.tls_key_file, names))
      spdlog::info(
          "TLS: no certificate yet: wrote a self-signed one for {} to {} (key {}, mode "
          "0600); clients pin its fingerprint",
          host, e.tls_cert_file, e.tls_key_file);
    tls_ = makeTlsServerContext(e.tls_cert_file, e.tls_key_file);
    tls_fingerprint_ = certificateFileFingerprint(e.tls_cert_file);
  } catch (const std::exception& ex) {
    throw std::runtime_error(e.tls_where + ": " + ex.what());
  }
  spdlog::info(
      "TLS certificate {} SHA-256 fingerprint {} (workers and handhelds: --tls "
      "--tls-fingerprint {})",
      e.tls_cert_file, tls_fingerprint_, tls_fingerprint_);
}

EditorApp::~EditorApp() {
  stop();
}

std::string EditorApp::start() {
  if (started_) return "already started";
  editor::Server::Options so = editor::Server::optionsFrom(room_);
  if (options_.listen_port) so.port = static_cast<std::uint16_t>(*options_.listen_port);
  so.handle_signals = options_.handle_signals;
  so.tls = tls_;
  so.clock = clock_;
  server_ = std::make_unique<editor::Server>(io_, *core_, so);
  server_->on_signal = [this](int sig) {
    if (sig == SIGUSR1) {
      openPairingWindow("SIGUSR1");
      return;
    }
    std::lock_guard lock(stop_mutex_);
    stop_requested_ = true;
    stop_cv_.notify_all();
  };
  if (auto ec = server_->listen())
    return fmt::format("editor.listen {}:{}: {}", so.host, so.port, ec.message());

  if (options_.http) {
    http::HttpServer::Options ho = http::HttpServer::optionsFrom(room_);
    if (options_.http_port) ho.port = *options_.http_port;
    if (room_.editor.tls_http) ho.tls = tls_;
    http::HttpCallbacks callbacks;
    callbacks.state = [this] {
      nlohmann::json state = core_->stateJson(clock_());
      // The phone's pairing URL (the dashboard's QR code): the code in the fragment, which
      // the page reads and no request carries.
      if (auto& pg = state["pairing"]; !room_.editor.public_url.empty() && pg.is_object() &&
                                       pg.value("open", false) &&
                                       !pg.value("code", std::string()).empty())
        pg["url"] = room_.editor.public_url + "/handheld#code=" + pg["code"].get<std::string>();
      state["tls"] = {{"enabled", tls_ != nullptr},
                      {"http", tls_ != nullptr && room_.editor.tls_http},
                      {"fingerprint_sha256", tls_fingerprint_},
                      {"refused", server_ ? server_->tlsRefused() : 0}};
      if (server_) {
        const auto cs = server_->connectionStats();
        state["connections"] = {
            {"unauthenticated", cs.limit.pending},
            {"max_unauthenticated", room_.editor.max_unauthenticated_connections},
            {"max_unauthenticated_per_address", room_.editor.max_unauthenticated_per_address},
            {"refused_total_cap", cs.limit.refused_total},
            {"refused_address_cap", cs.limit.refused_per_address},
            {"accept_errors", cs.accept_errors},
            {"accept_backoffs", cs.accept_backoffs}};
      }
      if (encoder_) state["h264"] = h264StateJson();
      if (recorder_) {
        const auto rs = recorder_->stats();
        state["recording"] = {{"recording", rs.recording},
                              {"segment", rs.current_segment},
                              {"last_closed", rs.last_closed_segment},
                              {"segments_closed", rs.segments_closed}};
      }
      return state;
    };
    callbacks.revoke_handheld = [this](const std::string& id) -> std::string {
      spdlog::info("Dashboard asks to revoke handheld {}", id);
      if (core_->revokeHandheld(id, clock_())) return {};
      return fmt::format(
          "handheld '{}' is not paired (or the devices file could not be "
          "written: see the editor's log)",
          id);
    };
    callbacks.open_pairing = [this](const std::string& who) -> nlohmann::json {
      const std::string code = openPairingWindow("the dashboard (" + who + ")");
      if (code.empty()) return nullptr;
      return {{"open", true}, {"code", code}, {"expires_in_s", room_.editor.pairing_code_s}};
    };
    callbacks.operator_request = [this](const std::string& body, const std::string& who) {
      using Status = editor::EditorCore::OperatorReply::Status;
      const auto r = core_->operatorRequest(body, who, editor::EditorTime::now());
      http::HttpCallbacks::ApiReply reply;
      reply.status = r.status == Status::Ok              ? 200
                     : r.status == Status::BadRequest    ? 400
                     : r.status == Status::UnknownCamera ? 404
                                                         : 409;
      reply.body = {
          {"ok", r.status == Status::Ok}, {"message", r.message}, {"operator", r.operator_}};
      if (r.status != Status::Ok) reply.body["error"] = r.message;
      return reply;
    };
    callbacks.handheld_socket = [this](http::WebSocketLink link, const std::string& peer) {
      return openWebHandheld(std::move(link), peer);
    };
    callbacks.enrol_request = [this](const std::string& body, const std::string& who) {
      const auto r = core_->enrolRequest(body, who, editor::EditorTime::now());
      http::HttpCallbacks::ApiReply reply;
      reply.status = r.status;
      reply.body = {{"ok", r.status == 200}, {"message", r.message}};
      if (r.status != 200) reply.body["error"] = r.message;
      return reply;
    };
    callbacks.metrics = [this](http::PrometheusText& text) {
      appendMetrics(text);
      appendH264Metrics(text);
      if (recorder_) recorder_->appendMetrics(text);
    };
    http_ = std::make_unique<http::HttpServer>(ho, hub_, std::move(callbacks));
    if (auto ec = http_->start())
      return fmt::format("editor.http {}:{}: {}", ho.host, ho.port, ec.message());
  }
  if (options_.recording.value_or(room_.recording.enabled)) {
    recorder_ =
        std::make_unique<recording::Recorder>(recording::Recorder::optionsFrom(room_), hub_);
    if (int rc = recorder_->start(); rc < 0)
      return fmt::format("recording.dir {}: {}", room_.recording.dir, std::strerror(-rc));
  }
  startH264();
  server_->start();
  io_thread_ = std::thread([this] {
    auto guard = asio::make_work_guard(io_);
    io_.run();
  });
  started_ = true;
  spdlog::info("Editor for room {} listening for workers and handhelds on {}:{}{}{}", room_.name,
               so.host, server_->port(),
               http_ ? fmt::format(", dashboard at {}", http_->dashboardUrl()) : "",
               tls_ ? " (TLS)" : "");
  return {};
}

http::WebSocketHandler EditorApp::openWebHandheld(http::WebSocketLink ws, const std::string& peer) {
  const editor::PeerId id = next_web_peer_++;
  auto shared = std::make_shared<http::WebSocketLink>(std::move(ws));
  auto bytes_in = std::make_shared<std::atomic<std::uint64_t>>(0);
  editor::PeerLink link;
  link.send = [shared](const v1::Envelope& env, bool) {
    std::string bytes;
    return env.SerializeToString(&bytes) && shared->send(std::move(bytes));
  };
  link.close = [shared](const std::string& reason) { shared->close(reason); };
  link.bytes_in = [bytes_in] { return bytes_in->load(); };
  // A browser cannot export its TLS session's keying material, so a page's proofs carry no
  // channel binding (proto/roomcast.proto, "Authentication"): as on plain TCP.
  link.channel_binding.clear();
  const editor::EditorTime accepted = clock_();
  spdlog::info("Phone page connected from {} (WebSocket, peer {}); waiting for it to authenticate",
               peer, id);
  asio::post(io_, [this, id, link = std::move(link), peer, accepted]() mutable {
    core_->onConnect(id, std::move(link), peer, accepted);
  });
  http::WebSocketHandler handler;
  handler.on_message = [this, id, shared, bytes_in, peer](const std::string& message) {
    bytes_in->fetch_add(message.size());
    auto env = std::make_shared<v1::Envelope>();
    if (!env->ParseFromString(message)) {
      // As a TCP frame that does not parse (common/framed_connection): Error, then closed.
      ++web_malformed_;
      spdlog::warn("Phone page {} sent a WebSocket message that is not an Envelope; closed", peer);
      v1::Envelope error;
      error.mutable_error()->set_code(v1::Error::ERROR_MALFORMED);
      error.mutable_error()->set_message("a WebSocket message must be one serialized Envelope");
      std::string bytes;
      if (error.SerializeToString(&bytes)) shared->send(std::move(bytes));
      shared->close("malformed envelope");
      return;
    }
    asio::post(io_, [this, id, env] { core_->onMessage(id, *env, clock_()); });
  };
  handler.on_close = [this, id](const std::string& reason) {
    asio::post(io_, [this, id, reason] { core_->onClose(id, reason, clock_()); });
  };
  return handler;
}

void EditorApp::wait() {
  std::unique_lock lock(stop_mutex_);
  stop_cv_.wait(lock, [this] { return stop_requested_; });
}

void EditorApp::stop() {
  if (stopped_) return;
  stopped_ = true;
  {
    std::lock_guard lock(stop_mutex_);
    stop_requested_ = true;
    stop_cv_.notify_all();
  }
  if (started_) {
    server_->stop();
    // Give the sessions a moment to close (their close handlers run on the io thread).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (server_->sessions() > 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    io_.stop();
    if (io_thread_.joinable()) io_thread_.join();
  }
  // No programme frame after this (the reframe thread's last one would meet the members
  // destroyed before the core).
  if (core_) core_->stopProgramme();
  if (encoder_) encoder_->stop();  // no packet after this: the publishers may go
  for (auto& p : publishers_) p->stop();
  if (recorder_) recorder_->stop();
  if (http_) http_->stop();
  if (started_) spdlog::info("Editor for room {} stopped", room_.name);
}

void EditorApp::startH264() {
  if (room_.output.publish.empty()) return;  // no consumer: nothing is encoded
  auto eo = output::ProgrammeEncoder::optionsFrom(room_);
  eo.wall_clock = [this] { return clock_().wall_us; };
  encoder_ = std::make_unique<output::ProgrammeEncoder>(std::move(eo));
  std::string urls;
  for (const auto& url : room_.output.publish) {
    output::Publisher::Options po;
    po.url = url;
    po.backoff.max_s = room_.output.publish_retry_max_s;
    po.request_key_frame = [e = encoder_.get()] { e->requestKeyFrame(); };
    publishers_.push_back(std::make_unique<output::Publisher>(std::move(po)));
    encoder_->addSink(publishers_.back().get());
    urls += (urls.empty() ? "" : ", ") + output::redactUrl(url);
  }
  for (auto& p : publishers_) p->start();
  encoder_->start();
  spdlog::info("The programme is encoded to H.264 ({} kbit/s, {} s key frames) for {}",
               room_.output.h264.bitrate_kbps, room_.output.h264.keyint_s, urls);
}

nlohmann::json EditorApp::h264StateJson() const {
  const auto s = encoder_->stats();
  nlohmann::json publish = nlohmann::json::array();
  for (const auto& p : publishers_) {
    const auto ps = p->stats();
    publish.push_back({{"url", ps.url},
                       {"state", output::Publisher::stateName(ps.state)},
                       {"connects", ps.connects},
                       {"failures", ps.failures},
                       {"packets", ps.packets},
                       {"bytes", ps.bytes},
                       {"dropped", ps.dropped},
                       {"last_error", ps.last_error},
                       {"retry_in_s", ps.retry_in_s},
                       {"publishing_s", ps.publishing_s},
                       {"latency_ms_p50", ps.latency_ms_p50},
                       {"latency_ms_p99", ps.latency_ms_p99}});
  }
  return {{"open", s.open},
          {"width", s.width},
          {"height", s.height},
          {"fps", room_.output.programme_fps},
          {"bitrate_kbps", room_.output.h264.bitrate_kbps},
          {"frames_in", s.frames_in},
          {"frames_replaced", s.frames_replaced},
          {"frames_encoded", s.frames_encoded},
          {"frames_repeated", s.frames_repeated},
          {"frames_scaled", s.frames_scaled},
          {"ticks_dropped", s.ticks_dropped},
          {"key_frames", s.key_frames},
          {"bytes", s.bytes},
          {"errors", s.errors},
          {"last_error", s.last_error},
          {"encode_ms_p50", s.encode_ms_p50},
          {"encode_ms_p99", s.encode_ms_p99},
          {"latency_ms_p50", s.latency_ms_p50},
          {"latency_ms_p99", s.latency_ms_p99},
          {"publish", std::move(publish)}};
}

void EditorApp::appendH264Metrics(http::PrometheusText& text) const {
  if (!encoder_) return;
  const auto s = encoder_->stats();
  const char* frames_help =
      "H.264 programme ticks: encoded (new and repeated), repeated (a gap), dropped (encoding "
      "behind the clock)";
  text.counter("roomcast_h264_frames_total", frames_help, static_cast<double>(s.frames_encoded),
               {{"kind", "encoded"}});
  text.counter("roomcast_h264_frames_total", frames_help, static_cast<double>(s.frames_repeated),
               {{"kind", "repeated"}});
  text.counter("roomcast_h264_frames_total", frames_help, static_cast<double>(s.ticks_dropped),
               {{"kind", "dropped"}});
  text.counter("roomcast_h264_bytes_total", "H.264 bytes encoded", static_cast<double>(s.bytes));
  text.counter("roomcast_h264_errors_total", "Programme frames not decoded, encoder errors",
               static_cast<double>(s.errors));
  text.gauge("roomcast_h264_encode_ms_p99", "Convert + encode time per frame, 99th percentile",
             s.encode_ms_p99);
  for (const auto& p : publishers_) {
    const auto ps = p->stats();
    const http::Labels url{{"url", ps.url}};
    text.gauge("roomcast_publish_up", "1 while publishing to the streaming server",
               ps.state == output::Publisher::State::Publishing ? 1 : 0, url);
    text.counter("roomcast_publish_bytes_total", "Bytes sent to the streaming server",
                 static_cast<double>(ps.bytes), url);
    text.counter("roomcast_publish_packets_total", "H.264 packets sent to the streaming server",
                 static_cast<double>(ps.packets), url);
    text.counter("roomcast_publish_dropped_total",
                 "Packets not sent while connected (the network behind)",
                 static_cast<double>(ps.dropped), url);
    text.counter("roomcast_publish_connects_total", "Connections that started publishing",
                 static_cast<double>(ps.connects), url);
    text.counter("roomcast_publish_failures_total",
                 "Failed connects and lost connections to the streaming server",
                 static_cast<double>(ps.failures), url);
  }
}

std::string EditorApp::openPairingWindow(const std::string& who) {
  const std::string code = core_->openPairingWindow(clock_(), who);
  if (code.empty() || !options_.print_pairing_code) return code;
  // The operator's console, not the log: under systemd, whose journal more users read than
  // the operator, standard output is the journal (JOURNAL_STREAM names it) and the code
  // stays on the dashboard only.
  struct stat st {};
  if (const char* journal = std::getenv("JOURNAL_STREAM");
      journal && ::fstat(STDOUT_FILENO, &st) == 0 &&
      fmt::format("{}:{}", st.st_dev, st.st_ino) == journal)
    return code;
  std::lock_guard lock(stdout_mutex_);
  std::fputs(fmt::format("pairing code {} valid {:.0f} s: roomcast-handheld --pair {} --editor "
                         "HOST:{}\n",
                         code, room_.editor.pairing_code_s, code, port())
                 .c_str(),
             stdout);
  std::fflush(stdout);
  return code;
}

int EditorApp::port() const {
  return server_ ? server_->port() : 0;
}
int EditorApp::httpPort() const {
  return http_ ? http_->port() : 0;
}

void EditorApp::appendMetrics(http::PrometheusText& text) const {
  const auto counters = core_->counters();
  for (const auto& m : core_->cameraMetrics(clock_())) {
    const http::Labels cam{{"camera", m.id}};
    text.gauge("roomcast_camera_up", "1 when the camera's worker is online or degraded",
               m.state == editor::CameraState::Offline ? 0 : 1, cam);
    text.gauge("roomcast_camera_degraded", "1 when the camera is degraded (late, lossy, slow)",
               m.state == editor::CameraState::Degraded ? 1 : 0, cam);
    text.gauge("roomcast_camera_fps", "Measured report rate per camera", m.fps, cam);
    text.gauge("roomcast_camera_tracking", "1 while the camera's tracker reports tracking",
               m.status == v1::TRACK_STATUS_TRACKING ? 1 : 0, cam);
    text.gauge("roomcast_camera_rho_front", "Bhattacharyya coefficient of E[S] vs the front model",
               m.rho_front, cam);
    text.gauge("roomcast_camera_full_frames", "1 while the camera is asked for full frames",
               m.full_frames ? 1 : 0, cam);
    text.counter("roomcast_reports_total", "Track reports accepted",
                 static_cast<double>(m.counters.reports), cam);
    text.counter("roomcast_reports_rejected_total", "Reports and frames rejected for bad values",
                 static_cast<double>(m.counters.reports_rejected + m.counters.frames_rejected),
                 cam);
    text.counter("roomcast_images_rejected_total",
                 "Images refused by their JPEG header (unreadable, larger than the camera or "
                 "editor.max_image_pixels), never decoded",
                 static_cast<double>(m.counters.images_rejected), cam);
    text.counter("roomcast_frames_total", "Frames received",
                 static_cast<double>(m.counters.thumbnails),
                 {{"camera", m.id}, {"kind", "thumbnail"}});
    text.counter("roomcast_frames_total", "Frames received",
                 static_cast<double>(m.counters.full_frames), {{"camera", m.id}, {"kind", "full"}});
    text.counter("roomcast_hints_total", "Re-initialisation hints sent",
                 static_cast<double>(m.counters.hints_sent), cam);
  }
  text.counter("roomcast_programme_frames_total", "Programme frames published",
               static_cast<double>(programme_frames_.load()));
  text.histogram("roomcast_programme_latency_seconds", "Capture to programme frame out",
                 latency_.snapshot());
  text.counter("roomcast_cuts_total", "Cuts of the programme (the director's and the operator's)",
               static_cast<double>(core_->cuts().size()));
  text.counter("roomcast_operator_actions_total", "Operator commands applied (POST /api/operator)",
               static_cast<double>(counters.operator_actions));
  text.counter("roomcast_operator_refused_total",
               "Operator commands refused (malformed, unknown camera, camera offline)",
               static_cast<double>(counters.operator_refused));
  text.counter("roomcast_websocket_malformed_total",
               "Phone page WebSocket messages that were not an Envelope (the page was closed)",
               static_cast<double>(web_malformed_.load()));
  text.counter("roomcast_ingress_bytes_total", "Bytes received from workers and handhelds",
               static_cast<double>(counters.ingress_bytes));
  text.gauge("roomcast_ingress_bytes_per_second", "Ingress rate over the last seconds",
             core_->ingressBytesPerS());
  text.counter("roomcast_protocol_errors_total", "Connections closed for a protocol error",
               static_cast<double>(counters.protocol_errors));
  text.counter("roomcast_handshake_timeouts_total", "Connections closed without a hello",
               static_cast<double>(counters.handshake_timeouts));
  text.counter("roomcast_motion_vectors_total", "Motion vectors received from handhelds",
               static_cast<double>(counters.motion_vectors));
  text.counter("roomcast_auth_ok_total", "Workers and handhelds that proved their key",
               static_cast<double>(counters.auth_ok));
  text.counter("roomcast_auth_failures_total",
               "Connections closed for a wrong proof, an unknown device or camera",
               static_cast<double>(counters.auth_failures));
  text.counter("roomcast_unauthenticated_total",
               "Connections closed for a hello without authentication",
               static_cast<double>(counters.unauthenticated));
  text.counter("roomcast_flood_closed_total",
               "Connections closed for more messages or bytes per second than "
               "editor.max_messages_per_s / max_bytes_per_s",
               static_cast<double>(counters.flood_closed));
  text.counter("roomcast_pairings_total", "Handhelds paired",
               static_cast<double>(counters.pairings));
  text.counter("roomcast_pairing_failures_total",
               "Pairing requests refused (pairing closed, address locked out, wrong code)",
               static_cast<double>(counters.pairing_failures));
  text.counter("roomcast_pairing_wrong_codes_total",
               "Wrong pairing codes compared (at most editor.pairing_max_failures per window)",
               static_cast<double>(counters.pairing_wrong_codes));
  text.counter("roomcast_tls_refused_total",
               "Connections closed before a session: plain clients on the TLS port, failed "
               "TLS handshakes",
               static_cast<double>(server_ ? server_->tlsRefused() : 0));
  if (server_) {
    const auto cs = server_->connectionStats();
    text.gauge("roomcast_unauthenticated_connections",
               "Connections on the editor port waiting to authenticate (accept to hello)",
               static_cast<double>(cs.limit.pending));
    text.counter("roomcast_connections_refused_total",
                 "Connections closed at accept: over editor.max_unauthenticated_connections "
                 "(cap=total) or editor.max_unauthenticated_per_address (cap=address)",
                 static_cast<double>(cs.limit.refused_total), {{"cap", "total"}});
    text.counter("roomcast_connections_refused_total",
                 "Connections closed at accept: over editor.max_unauthenticated_connections "
                 "(cap=total) or editor.max_unauthenticated_per_address (cap=address)",
                 static_cast<double>(cs.limit.refused_per_address), {{"cap", "address"}});
    text.counter("roomcast_accept_errors_total",
                 "Failed accepts on the editor port (out of file descriptors or memory)",
                 static_cast<double>(cs.accept_errors));
    text.counter("roomcast_accept_backoffs_total",
                 "Episodes of failed accepts, each waited out with a growing delay",
                 static_cast<double>(cs.accept_backoffs));
  }
  text.counter("roomcast_rejected_values_total",
               "Messages with NaN, infinite or out-of-range values (ignored)",
               static_cast<double>(counters.rejected_values));
}

}  // namespace roomcast::editor_app

// roomcast-worker: one per camera. Captures (V4L2, file, synthetic), tracks the person with
// the colour particle filter and streams reports and frames to the editor; or, with
// --no-editor, tracks on its own and writes the per-frame JSON lines (--report-file).
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/v4l2_source.hpp"
#include "roomcast/worker/worker.hpp"

namespace {

int usage(const std::string& message) {
  std::cerr << "roomcast-worker: " << message << "\n";
  return 2;
}

std::vector<std::string> videoNodes() {
  std::vector<std::string> nodes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("video", 0) == 0) nodes.push_back(entry.path().string());
  }
  std::sort(nodes.begin(), nodes.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return nodes;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "roomcast-worker: capture and track one camera, stream to the editor (or --no-editor)"};
  std::string source_uri, editor, camera_id, model_file, room_file, report_file, stats_file,
      start_ellipse, secret_file, auto_enrol_file;
  double auto_enrol_views_s = 120.0;
  std::string log_level = "info";
  bool no_editor = false, list_devices = false, tls = false;
  std::string tls_fingerprint;
  double duration_s = 0, source_retry_s = 1.0, reconnect_min_s = 0.2, reconnect_max_s = 3.0;
  double clock_interval_s = 3.0, idle_timeout_s = 15.0;
  std::int64_t max_frames = 0;
  app.add_option(
      "--source", source_uri,
      "v4l2:/dev/videoN[?width=&height=&fps=&format=mjpeg|yuyv], file:PATH[?loop=1&realtime=1], "
      "synthetic:ROOM.yaml?camera=ID[&seed=S]");
  app.add_option("--editor", editor, "editor address HOST:PORT");
  app.add_flag("--no-editor", no_editor,
               "standalone: track without an editor (needs --model or --auto-enrol)");
  app.add_option("--camera", camera_id, "camera id (as in the room file)");
  app.add_option("--model", model_file,
                 "target-model file (roomcast-enroll); the editor's models replace it");
  app.add_option("--start-ellipse", start_ellipse,
                 "x,y,hx,hy: the head on the first frame (with --model); tracking starts there "
                 "instead of searching, and the background is measured away from it");
  app.add_option("--auto-enrol", auto_enrol_file,
                 "no models yet: enrol the person from this camera (front from a detected face, "
                 "side and back as they turn), track with the models and write them to FILE");
  app.add_option("--auto-enrol-views-s", auto_enrol_views_s,
                 "after the front model, look for side and back views this long")
      ->capture_default_str();
  app.add_option("--room", room_file,
                 "room file: tracker parameters (and tracker.models) for standalone use");
  app.add_option("--report-file", report_file, "write one JSON object per frame to this file");
  app.add_option("--stats-file", stats_file, "write a JSON summary (counts, CPU, latency) at exit");
  app.add_option("--secret-file", secret_file, "room secret (HMAC key) shared with the editor");
  app.add_flag("--tls", tls,
               "TLS to the editor (editor.tls); without --tls-fingerprint the editor's certificate "
               "must be trusted by this host's CA store and name the --editor host");
  app.add_option("--tls-fingerprint", tls_fingerprint,
                 "pin the editor's certificate: its SHA-256 fingerprint (64 hex digits, ':' "
                 "allowed) as the editor logs it; implies --tls")
      ->envname("ROOMCAST_TLS_FINGERPRINT");
  app.add_option("--duration-s", duration_s,
                 "stop after this many seconds (0 = run until the source ends)");
  app.add_option("--max-frames", max_frames, "stop after this many frames (0 = no limit)");
  app.add_option("--source-retry-s", source_retry_s,
                 "delay between attempts to reopen an offline source")
      ->capture_default_str();
  app.add_option("--reconnect-min-s", reconnect_min_s,
                 "first reconnect delay (doubles up to --reconnect-max-s)")
      ->capture_default_str();
  app.add_option("--reconnect-max-s", reconnect_max_s, "longest reconnect delay")
      ->capture_default_str();
  app.add_option("--clock-interval-s", clock_interval_s,
                 "period of clock-offset rounds with the editor")
      ->capture_default_str();
  app.add_option("--idle-timeout-s", idle_timeout_s,
                 "drop an editor connection silent for this long")
      ->capture_default_str();
  app.add_flag("--list-devices", list_devices, "print V4L2 devices, formats and sizes, then exit");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  roomcast::initLogging("roomcast-worker", log_level);
  namespace rw = roomcast::worker;

  if (list_devices) {
    const auto nodes = videoNodes();
    if (nodes.empty()) {
      std::cout << "no V4L2 devices (/dev/video*) found\n";
      return 0;
    }
    rw::listV4l2Devices(nodes, std::cout);
    return 0;
  }
  if (source_uri.empty()) return usage("--source is required (see --help)");
  if (no_editor == !editor.empty()) return usage("give either --editor HOST:PORT or --no-editor");
  if (!(source_retry_s > 0) || !(reconnect_min_s > 0) || !(reconnect_max_s >= reconnect_min_s) ||
      !(clock_interval_s > 0) || !(idle_timeout_s > 0) || duration_s < 0 || max_frames < 0) {
    return usage("time options must be positive (and --reconnect-max-s >= --reconnect-min-s)");
  }

  rw::WorkerOptions options;
  std::vector<roomcast::tracking::TargetModel> models;
  try {
    if (!room_file.empty()) {
      const roomcast::RoomConfig room = roomcast::loadRoomConfig(room_file);
      options.tracker_params = roomcast::tracking::paramsFromSection(room.tracker);
      options.thumbnail_width_px = room.output.thumbnail_width_px;
      options.thumbnail_fps = room.output.thumbnail_fps;
      options.jpeg_quality = room.output.jpeg_quality;
      if (model_file.empty()) model_file = room.tracker.models;
    }
    if (!model_file.empty()) models = roomcast::tracking::loadModelFile(model_file);
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  if (!models.empty()) {
    const std::string problem =
        roomcast::tracking::Tracker::validate(options.tracker_params, models);
    if (!problem.empty()) return usage(model_file + ": " + problem);
  }
  if (!auto_enrol_file.empty() && !models.empty())
    return usage(
        "--auto-enrol builds the models: it excludes --model (and the room file's "
        "tracker.models)");
  if (!(auto_enrol_views_s > 0)) return usage("--auto-enrol-views-s must be positive");
  roomcast::tracking::Ellipse start{};
  if (!start_ellipse.empty()) {
    if (!roomcast::tracking::parseEllipse(start_ellipse, start))
      return usage("--start-ellipse '" + start_ellipse + "': expected x,y,hx,hy with axes >= 1");
    if (models.empty()) return usage("--start-ellipse needs target models (--model FILE)");
  }
  if (no_editor && models.empty() && auto_enrol_file.empty())
    return usage("--no-editor needs target models (--model FILE) or --auto-enrol FILE");

  std::string error;
  auto source = rw::createCaptureSource(source_uri, error);
  if (!source) return usage(error);
  if (source->open() < 0) return usage(source->offlineReason());
  const rw::SourceInfo info = source->info();

  if (camera_id.empty()) camera_id = "cam";
  options.camera_id = camera_id;
  options.report_file = report_file;
  if (!start_ellipse.empty()) {
    if (info.width_px > 0 && info.height_px > 0 &&
        (start.x < 0 || start.y < 0 || start.x >= info.width_px || start.y >= info.height_px))
      return usage("--start-ellipse '" + start_ellipse + "': the centre is outside the " +
                   std::to_string(info.width_px) + "x" + std::to_string(info.height_px) + " frame");
    options.start_ellipse = start;
  }
  options.local_models = std::move(models);
  options.auto_enrol_file = auto_enrol_file;
  options.auto_enrol_views_s = auto_enrol_views_s;
  options.source_retry_s = source_retry_s;
  options.duration_s = duration_s;
  options.max_frames = max_frames;
  if (!no_editor) {
    rw::Uplink::Params up;
    if (!roomcast::parseHostPort(editor, up.host, up.port))
      return usage("--editor '" + editor + "' is not HOST:PORT");
    up.camera_id = camera_id;
    up.backoff.initial_s = reconnect_min_s;
    up.backoff.max_s = reconnect_max_s;
    up.clock_interval_s = clock_interval_s;
    up.idle_timeout_s = idle_timeout_s;
    if (!tls_fingerprint.empty()) {
      up.tls.fingerprint = roomcast::normalizeFingerprint(tls_fingerprint);
      if (up.tls.fingerprint.empty())
        return usage("--tls-fingerprint '" + tls_fingerprint +
                     "' is not a SHA-256 fingerprint (64 hex digits)");
      tls = true;
    }
    up.tls.enabled = tls;
    if (!secret_file.empty()) {
      try {
        up.secret = roomcast::readSecretFile(secret_file);
      } catch (const std::exception& e) {
        return usage(std::string("--secret-file ") + e.what());
      }
    }
    options.uplink = up;
  }

  // SIGINT/SIGTERM stop the worker cleanly: blocked here (inherited by every thread), taken
  // by sigtimedwait below.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  spdlog::info("Worker {} starting: {} {}x{} at {:.1f} fps{}, {}", camera_id, info.uri,
               info.width_px, info.height_px, info.fps,
               info.jpeg_passthrough ? " (JPEG passthrough)" : "",
               no_editor ? "standalone" : "editor " + editor);
  rw::Worker worker(std::move(options), std::move(source));
  try {
    worker.start();
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  std::atomic<bool> done{false};
  std::thread signal_thread([&] {
    const timespec tick{0, 200'000'000};
    while (!done.load()) {
      const int sig = sigtimedwait(&signals, nullptr, &tick);
      if (sig == SIGINT || sig == SIGTERM) {
        spdlog::info("Got signal {}; stopping", sig);
        worker.requestStop();
        return;
      }
    }
  });
  worker.wait();
  worker.stop();
  done.store(true);
  signal_thread.join();
  spdlog::info("Worker {} stopped: {} frames captured, {} processed, {} dropped", camera_id,
               worker.framesCaptured(), worker.framesProcessed(), worker.framesDropped());
  if (!stats_file.empty()) {
    std::ofstream out(stats_file);
    out << worker.summaryJson() << "\n";
    if (!out) spdlog::error("Cannot write stats file {}", stats_file);
  }
  return 0;
}

// roomcast-http-demo: the HTTP output on its own, fed with generated frames, for testing it
// as a user would (browser, ffprobe, VLC, many viewers, the recorder) without workers. It
// draws a simple moving scene per camera of the room file (a head walking in front of a
// board), publishes thumbnails a few times a second, the programme and camera streams only
// while someone consumes them, and a /api/state document with the dashboard's fields
// (marked "demo": true; the rho values are a made-up smooth signal, not a tracker's).
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/clock.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/http/http_server.hpp"
#include "roomcast/http/series_history.hpp"
#include "roomcast/recording/recorder.hpp"

using namespace roomcast;
using namespace roomcast::http;
using namespace roomcast::recording;

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop = true;
}

struct Ellipse {
  double x, y, hx, hy;
};

// Where the demo head is in camera `index` at time t (s).
Ellipse headIn(int index, double t, int width, int height) {
  const double phase = t * 0.35 + index * 2.1;
  const double x = width * (0.5 + 0.32 * std::sin(phase));
  const double y = height * (0.42 + 0.05 * std::sin(phase * 2.3));
  const double scale = 0.9 + 0.25 * std::cos(phase * 0.7 + index);
  return {x, y, 0.055 * width * scale, 0.085 * height * scale};
}

double rhoFront(int index, double t) {
  // A smooth signal per camera whose maximum moves from camera to camera.
  return 0.55 + 0.4 * std::max(0.0, std::cos(t * 0.25 - index * 2.0944));
}

cv::Mat drawCamera(const CameraSection& camera, int index, double t, std::int64_t frame, int width,
                   int height) {
  cv::Mat image(height, width, CV_8UC3);
  const cv::Vec3d gain = camera.color_gain;
  for (int r = 0; r < height; ++r) {
    const double v = 70 + 60.0 * r / height;
    image.row(r).setTo(cv::Scalar(v * 0.9 * gain[0], v * 0.95 * gain[1], v * gain[2]));
  }
  const int shift = static_cast<int>(index * width * 0.07);
  cv::rectangle(image, {width / 8 + shift, height / 8}, {width * 7 / 8 + shift, height / 2},
                cv::Scalar(40, 70, 45), -1);  // the board
  cv::rectangle(image, {0, height * 3 / 4}, {width, height}, cv::Scalar(60, 75, 95), -1);
  const Ellipse e = headIn(index, t, width, height);
  cv::ellipse(image, {cvRound(e.x), cvRound(e.y + e.hy * 3.2)},
              {cvRound(e.hx * 1.9), cvRound(e.hy * 2.2)}, 0, 180, 360, cv::Scalar(150, 60, 40),
              -1);  // shoulders
  cv::ellipse(image, {cvRound(e.x), cvRound(e.y)}, {cvRound(e.hx), cvRound(e.hy)}, 0, 0, 360,
              cv::Scalar(120, 160, 215), -1);  // face
  cv::ellipse(image, {cvRound(e.x), cvRound(e.y - e.hy * 0.45)},
              {cvRound(e.hx * 1.05), cvRound(e.hy * 0.6)}, 0, 180, 360, cv::Scalar(30, 40, 60),
              -1);  // hair
  char text[96];
  std::snprintf(text, sizeof(text), "%s  frame %lld  t=%.2f s", camera.id.c_str(),
                static_cast<long long>(frame), t);
  cv::putText(image, text, {12, height - 16}, cv::FONT_HERSHEY_SIMPLEX, height / 800.0,
              cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roomcast-http-demo: the editor's HTTP output fed with generated frames"};
  std::string config_path;
  std::string host;
  int port = -1;
  double duration_s = 0;
  std::string record_dir;
  double segment_s = 0;
  int threads = 1;
  std::string log_level = "info";
  app.add_option("--config", config_path, "room file (cameras, editor.http, output, recording)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--host", host, "listen address (default editor.http of the room file)");
  app.add_option("--port", port, "listen port (default editor.http; 0 = any free port)");
  app.add_option("--duration-s", duration_s, "stop after this long (default: until Ctrl-C)");
  app.add_option("--record-dir", record_dir, "record the programme here (overrides recording)");
  app.add_option("--segment-s", segment_s,
                 "recording segment length (default recording.segment_s)");
  app.add_option("--threads", threads, "HTTP threads")->check(CLI::Range(1, 16));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return e.get_exit_code() == 0 ? code : 2;
  }
  initLogging("http-demo", log_level);

  RoomConfig room;
  HttpServer::Options options;
  try {
    room = loadRoomConfig(config_path);
    options = HttpServer::optionsFrom(room);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  if (!host.empty()) options.host = host;
  if (port >= 0) options.port = port;
  options.threads = threads;
  if (room.cameras.empty()) {
    std::fprintf(stderr, "%s: the room has no cameras\n", config_path.c_str());
    return 2;
  }

  FrameHub hub;
  std::mutex state_mutex;
  nlohmann::json state = nlohmann::json::object();
  std::atomic<std::uint64_t> frames_encoded{0}, cuts_total{0};
  std::unique_ptr<Recorder> recorder;

  HttpCallbacks callbacks;
  callbacks.state = [&] {
    std::lock_guard lock(state_mutex);
    nlohmann::json copy = state;
    if (recorder) {
      const auto s = recorder->stats();
      copy["recording"] = {{"active", s.recording},
                           {"segment", s.current_segment},
                           {"segments_closed", s.segments_closed}};
    }
    return copy;
  };
  callbacks.metrics = [&](PrometheusText& text) {
    text.counter("roomcast_demo_frames_encoded_total", "JPEG frames the demo encoded",
                 static_cast<double>(frames_encoded.load()));
    text.counter("roomcast_cuts_total", "cuts made", static_cast<double>(cuts_total.load()));
    if (recorder) recorder->appendMetrics(text);
  };

  HttpServer server(options, hub, callbacks);
  if (auto ec = server.start()) {
    spdlog::error("Cannot listen on {}:{}: {}; exiting", options.host, options.port, ec.message());
    return 1;
  }
  std::printf("dashboard: %s\n", server.dashboardUrl().c_str());
  std::fflush(stdout);
  spdlog::info("Serving the demo room '{}' ({} cameras) on http://{}:{}/", room.name,
               room.cameras.size(), options.host, server.port());

  if (!record_dir.empty() || room.recording.enabled) {
    Recorder::Options ropts = Recorder::optionsFrom(room);
    if (!record_dir.empty()) ropts.dir = record_dir;
    if (segment_s > 0) ropts.segment_s = segment_s;
    recorder = std::make_unique<Recorder>(ropts, hub);
    if (int err = recorder->start(); err != 0) {
      spdlog::error("Cannot record to {}: {}; exiting", ropts.dir, std::strerror(-err));
      return 1;
    }
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  const int width = room.scene.width_px, height = room.scene.height_px;
  const double fps = room.output.programme_fps;
  const double thumb_period_s = 1.0 / std::max(0.1, room.output.thumbnail_fps);
  const auto period = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / fps));
  const std::int64_t start_us = monotonicUs();
  std::string on_air = room.cameras.front().id;
  auto indexOf = [&](const std::string& id) {
    for (int i = 0; i < static_cast<int>(room.cameras.size()); ++i) {
      if (room.cameras[i].id == id) return i;
    }
    return 0;
  };
  double shot_start_s = 0;
  std::vector<double> last_thumb(room.cameras.size(), -1e9);
  std::vector<nlohmann::json> thumb_ellipse(room.cameras.size());
  nlohmann::json cuts = nlohmann::json::array();
  SeriesHistory rho_history;
  auto next = std::chrono::steady_clock::now();
  for (std::int64_t frame = 0; !g_stop; ++frame) {
    const double t = static_cast<double>(monotonicUs() - start_us) * 1e-6;
    if (duration_s > 0 && t >= duration_s) break;
    const std::int64_t capture_us = wallTimeUs();

    // Demo director: highest rho, at least director.min_shot_s per shot.
    int best = 0;
    for (int i = 1; i < static_cast<int>(room.cameras.size()); ++i) {
      if (rhoFront(i, t) > rhoFront(best, t)) best = i;
    }
    const std::string best_id = room.cameras[best].id;
    if (best_id != on_air && t - shot_start_s >= room.director.min_shot_s &&
        rhoFront(best, t) > rhoFront(indexOf(on_air), t) + room.director.switch_margin) {
      cuts.push_back({{"time_us", capture_us},
                      {"from", on_air},
                      {"to", best_id},
                      {"reason", "demo: higher rho"},
                      {"rho_from", rhoFront(indexOf(on_air), t)},
                      {"rho_to", rhoFront(best, t)}});
      if (cuts.size() > 100) cuts.erase(cuts.begin());
      ++cuts_total;
      on_air = best_id;
      shot_start_s = t;
    }

    nlohmann::json cameras = nlohmann::json::array();
    for (int i = 0; i < static_cast<int>(room.cameras.size()); ++i) {
      const auto& camera = room.cameras[i];
      const bool programme = camera.id == on_air && hub.wanted(kProgrammeStream);
      const bool full = hub.wanted(cameraStream(camera.id));
      const bool thumb = t - last_thumb[i] >= thumb_period_s;
      const double rho = rhoFront(i, t);
      const Ellipse e = headIn(i, t, width, height);
      if (programme || full || thumb) {
        // No work without a consumer: draw and encode only what someone will receive.
        const cv::Mat image = drawCamera(camera, i, t, frame, width, height);
        if (programme || full) {
          auto jpeg =
              std::make_shared<const std::string>(encodeJpeg(image, room.output.jpeg_quality));
          ++frames_encoded;
          if (programme) hub.publish(kProgrammeStream, jpeg, capture_us);
          if (full) hub.publish(cameraStream(camera.id), jpeg, capture_us);
        }
        if (thumb) {
          last_thumb[i] = t;
          const Ellipse te = headIn(i, t, width, height);
          thumb_ellipse[i] = {{"x_px", te.x}, {"y_px", te.y}, {"hx_px", te.hx}, {"hy_px", te.hy}};
          auto jpeg = std::make_shared<const std::string>(encodeJpeg(
              resizeToWidth(image, room.output.thumbnail_width_px), room.output.jpeg_quality));
          ++frames_encoded;
          hub.publish(thumbnailStream(camera.id), jpeg, capture_us);
        }
      }
      const char* track = rho > 0.7 ? "tracking" : (rho > 0.6 ? "lost" : "searching");
      nlohmann::json c = {{"id", camera.id},
                          {"status", "online"},
                          {"reason", ""},
                          {"track", track},
                          {"fps", fps},
                          {"rho",
                           {{"front", rho},
                            {"side", 0.5 + 0.3 * std::sin(t * 0.3 + i)},
                            {"back", 0.35 + 0.1 * std::cos(t * 0.2 + i)}}},
                          {"report_age_ms", 1000.0 / fps},
                          {"width_px", width},
                          {"height_px", height},
                          {"wide", camera.wide},
                          {"on_air", camera.id == on_air}};
      c["ellipse"] = {{"x_px", e.x}, {"y_px", e.y}, {"hx_px", e.hx}, {"hy_px", e.hy}};
      c["thumbnail_ellipse"] = thumb_ellipse[i];
      rho_history.add(camera.id, capture_us, rho);
      c["rho_history"] = rho_history.toJson(camera.id);
      cameras.push_back(std::move(c));
    }
    {
      std::lock_guard lock(state_mutex);
      state["demo"] = true;
      state["room"] = room.name;
      state["time_us"] = capture_us;
      state["on_air"] = on_air;
      state["shot_s"] = t - shot_start_s;
      state["cameras"] = std::move(cameras);
      state["cuts"] = cuts;
      // The editor's shape (MouseService::stateJson), without an input service.
      state["handhelds"] = {{"injector", "none"},
                            {"injector_state", "demo: no input service"},
                            {"controller", nullptr},
                            {"sessions", nlohmann::json::array()}};
      state["face_handhelds"] = nlohmann::json::array();
    }
    next += period;
    if (next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now();
    std::this_thread::sleep_until(next);
  }
  spdlog::info("Stopping the demo: closing viewers{}", recorder ? " and the open recording" : "");
  if (recorder) recorder->stop();
  server.stop();
  return 0;
}

// roomcast-eval worker: what one camera worker costs. Runs the real roomcast-worker program
// on a synthetic camera (640x480 at 30 fps in the example room) against an in-process fake
// editor on 127.0.0.1, and again with --no-editor, and reports worker CPU (whole process,
// and without the capture thread, which renders the synthetic scene -- the "camera"),
// capture-to-report latency (sent: measured inside the worker when the report is queued on
// the socket; received: at the fake editor, same host clock), frames dropped and what was
// sent. Optionally a third run with full frames on (the camera on air). With --tls every
// editor run is repeated over TLS (a self-signed certificate, the worker pinning it), so the
// cost of TLS is measured in the same run. --size WxH and --fps F render the camera at another
// size and rate (a copy of the room file beside it with those scene: keys, removed at the end):
// the goals are 640x480 at 30 fps and 1288x728 at 10 fps, with every cue and the
// person detector on (the room file's tracker: section, as a worker gets it from the editor).
// The CPU figures are the process's (getrusage of the child, every thread, OpenCV's pool
// included) over its wall time; on a machine shared with other work they are upper bounds.
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "eval_enrolment.hpp"
#include "eval_registry.hpp"
#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/framed_connection.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/common/tls.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/worker/latency_stats.hpp"

extern char** environ;

namespace {

namespace asio = boost::asio;
using asio::ip::tcp;
using nlohmann::json;
namespace v1 = roomcast::v1;

struct Options {
  std::string scene = "config/classroom.yaml";
  std::string camera = "cam1";
  std::uint64_t seed = 1;
  double seconds = 20;
  bool full_frames = false;
  bool head_crops = false;
  bool as_json = false;
  bool tls = false;
  std::string worker;
  std::string size;  // WxH: render the camera at this size (scene.width_px, height_px)
  double fps = 0;    // render at this rate (scene.fps); 0: the room file's
};

// A copy of the room file with the scene's size and rate replaced, beside it (its relative
// paths resolve against its folder), or "" when nothing is replaced.
std::string sceneVariant(const Options& o) {
  if (o.size.empty() && !(o.fps > 0)) return "";
  YAML::Node root = YAML::LoadFile(o.scene);
  if (!o.size.empty()) {
    int w = 0, h = 0;
    if (std::sscanf(o.size.c_str(), "%dx%d", &w, &h) != 2 || w < 32 || h < 32)
      throw std::runtime_error("--size " + o.size + ": expected WxH, e.g. 1288x728");
    root["scene"]["width_px"] = w;
    root["scene"]["height_px"] = h;
  }
  if (o.fps > 0) root["scene"]["fps"] = o.fps;
  const std::filesystem::path src(o.scene);
  const std::filesystem::path out =
      src.parent_path() / (".roomcast-eval-worker-" + std::to_string(getpid()) + ".yaml");
  std::ofstream f(out);
  f << YAML::Dump(root) << "\n";
  if (!f) throw std::runtime_error("cannot write " + out.string());
  return out.string();
}

// Target models of the camera's person from ground truth (front, side and back frames of
// the first ten scene seconds, as roomcast-enroll --groundtruth chooses them).
std::vector<roomcast::tracking::TargetModel> enrol(
    const roomcast::RoomConfig& room, const Options& o,
    const roomcast::tracking::Tracker::Params& params) {
  roomcast::SyntheticScene scene(room, o.seed);
  const int cam = scene.cameraIndex(o.camera);
  if (cam < 0) throw std::runtime_error("camera '" + o.camera + "' is not in " + o.scene);
  std::vector<roomcast::SceneTruth> truth;
  const std::int64_t frames =
      std::min<std::int64_t>(scene.frameCount(), static_cast<std::int64_t>(scene.fps() * 10));
  for (std::int64_t f = 0; f < frames; ++f) truth.push_back(scene.truth(f));
  std::vector<roomcast::tracking::TargetModel> models =
      roomcast::eval::modelsOf(roomcast::eval::enrolFromTruth(scene, truth, cam, params.layout));
  if (models.empty())
    throw std::runtime_error("no frame of " + o.camera + " shows the head well enough to enrol");
  return models;
}

// The editor's side, just enough for a worker: the room-secret handshake (as the real editor
// runs it: the worker must prove the key before its hello), config at hello, clock pongs,
// report timing.
class FakeEditor {
 public:
  // `stream`: sent after the config when it asks for anything (full frames, head crops).
  FakeEditor(v1::WorkerConfig config, v1::StreamControl stream, std::string secret,
             std::shared_ptr<asio::ssl::context> tls = nullptr)
      : tls_(std::move(tls)),
        config_(std::move(config)),
        stream_(std::move(stream)),
        secret_(std::move(secret)),
        work_(asio::make_work_guard(io_)),
        acceptor_(io_, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)) {
    accept();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~FakeEditor() {
    asio::post(io_, [this] {
      acceptor_.close();
      if (conn_) conn_->close("eval done");
    });
    work_.reset();
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  roomcast::worker::LatencyStats received_latency;
  std::atomic<std::uint64_t> reports{0}, thumbnails{0}, full{0}, crops{0}, bytes{0}, statuses{0};
  std::atomic<bool> authenticated{false};

 private:
  void accept() {
    acceptor_.async_accept([this](boost::system::error_code ec, tcp::socket s) {
      if (ec) return;
      if (!tls_) {
        startSession(roomcast::MaybeTlsStream(std::move(s)));
      } else {
        auto stream = std::make_shared<roomcast::MaybeTlsStream>(std::move(s), *tls_);
        roomcast::asyncTlsServerAccept(stream, std::chrono::milliseconds(5000), std::string(),
                                       [this, stream](const std::string& error) {
                                         if (error.empty()) startSession(std::move(*stream));
                                       });
      }
      accept();
    });
  }
  void startSession(roomcast::MaybeTlsStream stream) {
    conn_ = std::make_shared<roomcast::FramedConnection>(std::move(stream),
                                                         roomcast::FramedConnection::Options{});
    conn_->start([this](const v1::Envelope& e) { onMessage(e); }, [](const std::string&) {});
  }
  void onMessage(const v1::Envelope& e) {
    const std::int64_t now = roomcast::wallTimeUs();
    bytes += static_cast<std::uint64_t>(e.ByteSizeLong());
    if (e.has_clock_ping()) {
      v1::Envelope pong;
      pong.mutable_clock_pong()->set_id(e.clock_ping().id());
      pong.mutable_clock_pong()->set_t0_us(e.clock_ping().t0_us());
      pong.mutable_clock_pong()->set_t1_us(now);
      pong.mutable_clock_pong()->set_t2_us(roomcast::wallTimeUs());
      conn_->send(pong);
    } else if (e.has_auth_response()) {
      const auto& a = e.auth_response();
      if (a.mac().empty()) {
        counter_ = a.counter_nonce();
        nonce_ = roomcast::randomBytes(roomcast::kAuthNonceBytes);
        v1::Envelope ch;
        ch.mutable_auth_challenge()->set_nonce(nonce_);
        ch.mutable_auth_challenge()->set_protocol_version(roomcast::kProtocolVersion);
        ch.mutable_auth_challenge()->set_mac(
            roomcast::editorAuthMac(secret_, a.identity(), counter_, nonce_));
        conn_->send(ch);
      } else if (roomcast::constantTimeEqual(
                     a.mac(),
                     roomcast::clientAuthMac(secret_, "worker", a.identity(), nonce_, counter_))) {
        authenticated = true;
      } else {
        conn_->close("wrong proof");
      }
    } else if (e.has_worker_hello()) {
      if (!secret_.empty() && !authenticated) {
        conn_->close("hello without authentication");
        return;
      }
      v1::Envelope cfg;
      *cfg.mutable_worker_config() = config_;
      conn_->send(cfg);
      if (stream_.full_frames() || stream_.head_crops()) {
        v1::Envelope sc;
        *sc.mutable_stream_control() = stream_;
        conn_->send(sc);
      }
    } else if (e.has_track_report()) {
      ++reports;
      received_latency.add(now - e.track_report().capture_time_us());
    } else if (e.has_frame()) {
      switch (e.frame().kind()) {
        case v1::FRAME_KIND_FULL:
          ++full;
          break;
        case v1::FRAME_KIND_HEAD_CROP:
          ++crops;
          break;
        default:
          ++thumbnails;
      }
    } else if (e.has_camera_status()) {
      ++statuses;
    }
  }

  std::shared_ptr<asio::ssl::context> tls_;  // before the connection that uses it
  v1::WorkerConfig config_;
  v1::StreamControl stream_;
  std::string secret_, nonce_, counter_;
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  tcp::acceptor acceptor_;
  std::shared_ptr<roomcast::FramedConnection> conn_;
  std::thread thread_;
};

struct RunResult {
  json stats;  // the worker's own --stats-file
  double child_cpu_s = 0;
  int exit_code = -1;
};

RunResult runWorker(const std::string& exe, const std::vector<std::string>& args,
                    const std::string& stats_file) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
    throw std::runtime_error("cannot start " + exe);
  }
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.child_cpu_s =
      ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
  std::ifstream in(stats_file);
  if (in) r.stats = json::parse(in, nullptr, false);
  if (r.exit_code != 0 || !r.stats.is_object()) {
    throw std::runtime_error(exe + " exited with status " + std::to_string(r.exit_code) +
                             " (its log is above)");
  }
  return r;
}

json summarise(const std::string& mode, const RunResult& r, const FakeEditor* editor) {
  const json& s = r.stats;
  const double wall = s.value("wall_s", 1.0);
  const json& cpu = s["cpu"];
  const double capture_s = cpu.value("capture_thread_s", 0.0);
  const double total_s = r.child_cpu_s;
  json j;
  j["mode"] = mode;
  j["exit_code"] = r.exit_code;
  j["wall_s"] = wall;
  j["frames_captured"] = s.value("frames_captured", 0);
  j["frames_processed"] = s.value("frames_processed", 0);
  j["frames_dropped"] = s.value("frames_dropped", 0);
  j["cpu_percent"] = 100.0 * total_s / wall;
  j["cpu_percent_without_renderer"] = 100.0 * (total_s - capture_s) / wall;
  j["cpu_percent_threads"] = {{"capture_render", 100.0 * capture_s / wall},
                              {"tracking", 100.0 * cpu.value("tracking_thread_s", 0.0) / wall},
                              {"encoder", 100.0 * cpu.value("encoder_thread_s", 0.0) / wall},
                              {"network", 100.0 * cpu.value("network_thread_s", 0.0) / wall},
                              {"detector", 100.0 * cpu.value("detector_thread_s", 0.0) / wall}};
  j["tracker_update_ms_p50"] = s["tracker_update_ms"].value("p50", 0.0);
  j["tracker_update_ms_p99"] = s["tracker_update_ms"].value("p99", 0.0);
  j["tracker_update_cpu_ms_p50"] = s["tracker_update_ms"].value("cpu_p50", 0.0);
  j["tracker_update_cpu_ms_p99"] = s["tracker_update_ms"].value("cpu_p99", 0.0);
  if (s.contains("person_detector")) {
    const json& d = s["person_detector"];
    j["person_detector"] = {{"runs_per_s", d.value("runs", 0.0) / wall},
                            {"people_found", d.value("people_found", 0)},
                            {"skipped_busy", d.value("skipped_busy", 0)},
                            {"ms_p50", d.value("ms_p50", 0.0)},
                            {"ms_p99", d.value("ms_p99", 0.0)}};
  }
  const json& lat =
      editor ? s["latency_capture_to_report_sent"] : s["latency_capture_to_report_written"];
  j["latency_p50_ms"] = lat.value("p50_us", 0.0) / 1000.0;
  j["latency_p99_ms"] = lat.value("p99_us", 0.0) / 1000.0;
  j["latency_measured"] =
      editor ? "capture to report queued on the socket" : "capture to report line written";
  if (editor) {
    j["received_latency_p50_ms"] = editor->received_latency.percentileUs(50) / 1000.0;
    j["received_latency_p99_ms"] = editor->received_latency.percentileUs(99) / 1000.0;
    j["reports_received"] = editor->reports.load();
    j["thumbnails_received"] = editor->thumbnails.load();
    j["full_frames_received"] = editor->full.load();
    j["head_crops_received"] = editor->crops.load();
    j["uplink_kbit_s"] = editor->bytes.load() * 8.0 / 1000.0 / wall;
  }
  return j;
}

int runWith(const Options& o);

int run(Options o) {
  const std::string variant = sceneVariant(o);
  if (variant.empty()) return runWith(o);
  const std::string asked = o.scene;
  o.scene = variant;
  try {
    const int rc = runWith(o);
    std::filesystem::remove(variant);
    return rc;
  } catch (...) {
    std::filesystem::remove(variant);
    throw;
  }
}

int runWith(const Options& o) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(o.scene);
  const auto params = roomcast::tracking::paramsFromSection(room.tracker);
  const auto models = enrol(room, o, params);
  std::string exe = o.worker;
  if (exe.empty())
    exe = (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "roomcast-worker")
              .string();
  if (!std::filesystem::exists(exe))
    throw std::runtime_error("roomcast-worker not found at " + exe + " (use --worker)");

  const auto tmp =
      std::filesystem::temp_directory_path() / ("roomcast-eval-worker-" + std::to_string(getpid()));
  std::filesystem::create_directories(tmp);
  const std::string model_file = (tmp / "person.yml").string();
  roomcast::tracking::saveModelFile(model_file, models);
  const std::string source = "synthetic:" + std::filesystem::absolute(o.scene).string() +
                             "?camera=" + o.camera + "&seed=" + std::to_string(o.seed);
  const std::string seconds = std::to_string(o.seconds);

  v1::WorkerConfig config;
  config.set_camera_id(o.camera);
  *config.mutable_tracker() = roomcast::tracking::toProto(params);
  for (const auto& m : models) *config.add_models() = roomcast::tracking::toProto(m);
  config.set_thumbnail_width_px(static_cast<std::uint32_t>(room.output.thumbnail_width_px));
  config.set_thumbnail_fps(static_cast<float>(room.output.thumbnail_fps));
  config.set_jpeg_quality(static_cast<std::uint32_t>(room.output.jpeg_quality));
  config.set_report_hypotheses(5);

  json rows = json::array();
  {
    const std::string stats = (tmp / "standalone.json").string();
    const auto r =
        runWorker(exe,
                  {"--no-editor", "--camera", o.camera, "--source", source, "--model", model_file,
                   "--room", o.scene, "--report-file", (tmp / "standalone.jsonl").string(),
                   "--duration-s", seconds, "--stats-file", stats, "--log-level", "warn"},
                  stats);
    rows.push_back(summarise("no-editor", r, nullptr));
  }
  std::shared_ptr<asio::ssl::context> tls;
  std::string fingerprint;
  if (o.tls) {
    const std::string cert = (tmp / "tls.crt").string(), key = (tmp / "tls.key").string();
    roomcast::ensureSelfSignedCertificate(cert, key, {"127.0.0.1"});
    tls = roomcast::makeTlsServerContext(cert, key);
    fingerprint = roomcast::certificateFileFingerprint(cert);
  }
  // The editor's asks: nothing, full frames (the camera on air), head crops (head pose on).
  for (const std::string ask : {"", "full-frames", "head-crops"}) {
    if ((ask == "full-frames" && !o.full_frames) || (ask == "head-crops" && !o.head_crops))
      continue;
    v1::StreamControl stream;
    if (ask == "full-frames") {
      stream.set_full_frames(true);
      stream.set_reason("on air");
    } else if (ask == "head-crops") {
      stream.set_head_crops(true);
      stream.set_head_crop_fps(static_cast<float>(room.headpose.crop_fps));
      stream.set_head_crop_scale(static_cast<float>(room.headpose.crop_scale));
      stream.set_reason("head pose");
    }
    for (bool over_tls : {false, true}) {
      if (over_tls && !o.tls) continue;
      // As in a room, the worker proves the room secret before its hello.
      const std::string secret = roomcast::toHex(roomcast::randomBytes(16));
      const std::string key_file = (tmp / "room.key").string();
      roomcast::writeSecretFile(key_file, secret + "\n");
      FakeEditor editor(config, stream, secret, over_tls ? tls : nullptr);
      const std::string mode =
          std::string("editor") + (ask.empty() ? "" : "+" + ask) + (over_tls ? "+tls" : "");
      const std::string stats = (tmp / (mode + ".json")).string();
      std::vector<std::string> args = {
          "--editor",      "127.0.0.1:" + std::to_string(editor.port()),
          "--camera",      o.camera,
          "--source",      source,
          "--duration-s",  seconds,
          "--stats-file",  stats,
          "--log-level",   "warn",
          "--secret-file", key_file};
      if (over_tls) args.insert(args.end(), {"--tls-fingerprint", fingerprint});
      const auto r = runWorker(exe, args, stats);
      if (!editor.authenticated) throw std::runtime_error("the worker did not authenticate");
      rows.push_back(summarise(mode, r, &editor));
    }
  }
  std::filesystem::remove_all(tmp);

  json out = {{"camera", o.camera},   {"scene", o.scene},        {"seed", o.seed},
              {"seconds", o.seconds}, {"models", models.size()}, {"runs", rows}};
  if (o.as_json) {
    // One run per line, so that shell tests can pick a run with grep.
    json head = out;
    head.erase("runs");
    std::string text = head.dump();
    text.pop_back();
    std::cout << text << ",\"runs\":[\n";
    for (std::size_t i = 0; i < rows.size(); ++i)
      std::cout << rows[i].dump() << (i + 1 < rows.size() ? ",\n" : "\n");
    std::cout << "]}\n";
    return 0;
  }
  std::printf(
      "worker on synthetic %s (%s, seed %llu), %dx%d at %.0f fps, %.0f s per run, %zu target "
      "models, person detector %.1f Hz\n",
      o.camera.c_str(), o.scene.c_str(), static_cast<unsigned long long>(o.seed),
      room.scene.width_px, room.scene.height_px, room.scene.fps, o.seconds, models.size(),
      params.detector_rate_hz);
  auto count = [](const json& r, const char* key) {
    return r.contains(key) ? std::to_string(r[key].get<std::uint64_t>()) : std::string("-");
  };
  std::printf("%-22s %6s %8s %7s %5s %7s %7s %7s %9s %9s %9s %9s %8s %7s %7s %6s %6s\n", "mode",
              "cpu%", "cpu%-rnd", "track%", "det%", "upd p50", "upd p99", "cpu p99", "p50 ms",
              "p99 ms", "rx p50", "rx p99", "dropped", "frames", "thumbs", "full", "crops");
  for (const auto& r : rows) {
    std::printf(
        "%-22s %6.1f %8.1f %7.1f %5.1f %7.2f %7.2f %7.2f %9.2f %9.2f %9s %9s %8llu %7llu %7s %6s "
        "%6s\n",
        r["mode"].get<std::string>().c_str(), r["cpu_percent"].get<double>(),
        r["cpu_percent_without_renderer"].get<double>(),
        r["cpu_percent_threads"]["tracking"].get<double>(),
        r["cpu_percent_threads"]["detector"].get<double>(),
        r["tracker_update_ms_p50"].get<double>(), r["tracker_update_ms_p99"].get<double>(),
        r["tracker_update_cpu_ms_p99"].get<double>(), r["latency_p50_ms"].get<double>(),
        r["latency_p99_ms"].get<double>(),
        r.contains("received_latency_p50_ms")
            ? std::to_string(r["received_latency_p50_ms"].get<double>()).substr(0, 5).c_str()
            : "-",
        r.contains("received_latency_p99_ms")
            ? std::to_string(r["received_latency_p99_ms"].get<double>()).substr(0, 5).c_str()
            : "-",
        static_cast<unsigned long long>(r["frames_dropped"].get<std::uint64_t>()),
        static_cast<unsigned long long>(r["frames_processed"].get<std::uint64_t>()),
        count(r, "thumbnails_received").c_str(), count(r, "full_frames_received").c_str(),
        count(r, "head_crops_received").c_str());
  }
  std::printf(
      "cpu%%: whole worker process (one core = 100); cpu%%-rnd: without the capture thread, which "
      "renders "
      "the synthetic scene (the camera's work); track%%: the tracking thread.\np50/p99: capture to "
      "report queued on the socket "
      "(no-editor: "
      "to report line written); rx: capture to report received by the fake editor.\n"
      "det%%: the person detector's thread; upd: the tracker's update (ms, without the "
      "detector; wall time), cpu p99: its CPU time (on a loaded host the wall time's tail is "
      "preemption).\nGoals (issue 27): cpu%%-rnd <= 25 (all cues and detectors), upd p99 <= 2 ms. "
      "On a shared machine these are upper bounds.\n");
  return 0;
}

const roomcast::eval::Registrar kWorker(
    "worker",
    "worker CPU, capture-to-report latency and drops on a synthetic camera, with and without an "
    "editor",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto o = std::make_shared<Options>();
      app.add_option("--scene", o->scene, "room file with the synthetic classroom")
          ->capture_default_str();
      app.add_option("--camera", o->camera, "camera id")->capture_default_str();
      app.add_option("--seed", o->seed, "scene seed")->capture_default_str();
      app.add_option("--seconds", o->seconds, "length of each run")->capture_default_str();
      app.add_flag("--full-frames", o->full_frames,
                   "also run with full frames on (the camera on air)");
      app.add_flag("--head-crops", o->head_crops,
                   "also run with head crops on (head pose: headpose.crop_fps, crop_scale)");
      app.add_option("--worker", o->worker,
                     "path of roomcast-worker (default: beside roomcast-eval)");
      app.add_option("--size", o->size,
                     "render the camera at WxH (e.g. 1288x728) instead of the room's scene size");
      app.add_option("--fps", o->fps, "render at this frame rate instead of the room's");
      app.add_flag("--json", o->as_json, "print one JSON object");
      app.add_flag("--tls", o->tls,
                   "repeat every editor run over TLS (self-signed certificate, pinned)");
      return [o] { return run(*o); };
    });

}  // namespace

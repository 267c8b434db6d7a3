// roomcast-eval director: the real editor (EditorApp: core, Asio server, HTTP output) and
// the real workers (roomcast::worker::Worker with the synthetic classroom as their source)
// in one process, talking over loopback TCP, in real time. Measures what a viewer of the
// programme would notice: is the most frontal camera on air, does the camera on air show the
// lecturer at all, does each camera track the lecturer or something else (the lock figures of
// eval_stats.hpp), how often and how short are
// the shots, how fast does a camera re-acquire the head after the pillar hid it (with and
// without the epipolar hints, two runs), the capture -> programme latency, with optional
// MJPEG viewers pulling /stream.mjpg, and the editor's ingress bytes per second.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "eval_loopback.hpp"
#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/editor_app/editor_app.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/latency_stats.hpp"
#include "roomcast/worker/synthetic_source.hpp"
#include "roomcast/worker/worker.hpp"

namespace {

using roomcast::eval::percentile;

namespace asio = boost::asio;
namespace v1 = roomcast::v1;
using nlohmann::json;

struct Options {
  std::string scene = "config/classroom.yaml";
  std::uint64_t seed = 1;
  bool json_out = false;
  long frames = 0;  // 0 = the scene's duration
  int cameras = 0;  // 0 = the room's; more adds synthetic cameras, fewer runs the first ones
  int viewers = 0;  // MJPEG viewers of /stream.mjpg during the hinted run
  double viewer_toggle_s = 0;  // > 0: the viewers come and go in windows this long
  bool staggered = false;      // the cameras' frame 0 when each source opens (no common epoch)
  bool skip_without = false;
  std::string timeline;  // CSV per scene frame: truth, every camera's report, programme
};

// The room file the workers read: the given one, or a copy with extra synthetic cameras
// (along the front wall and the back corners) for load measurements.
std::string roomFileWithCameras(const std::string& path, int cameras, const std::string& dir) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(path);
  if (cameras <= static_cast<int>(room.cameras.size())) return path;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string anchor = "\ncameras:\n";
  const auto at = yaml.find(anchor);
  if (at == std::string::npos)
    throw std::runtime_error(path + ": no top-level 'cameras:' list to extend");
  static const char* poses[] = {
      "{position_m: [4.0, 0.3, 2.4], look_at_m: [4.0, 3.0, 1.3], hfov_deg: 60}",
      "{position_m: [0.4, 5.6, 2.3], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 58}",
      "{position_m: [7.6, 5.6, 2.3], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 58}",
      "{position_m: [2.0, 0.4, 2.2], look_at_m: [4.5, 3.0, 1.4], hfov_deg: 58}",
      "{position_m: [6.0, 0.4, 2.2], look_at_m: [3.5, 3.0, 1.4], hfov_deg: 58}"};
  std::string extra;
  for (int i = static_cast<int>(room.cameras.size()); i < cameras; ++i) {
    const int k = i - static_cast<int>(room.cameras.size());
    if (k >= 5) throw std::runtime_error("at most 5 extra synthetic cameras");
    extra += fmt::format("  - id: extra{}\n    source: synthetic\n    pose: {}\n", k + 1, poses[k]);
  }
  yaml.insert(at + anchor.size(), extra);
  const std::string out = dir + "/room-" + std::to_string(cameras) + "-cameras.yaml";
  std::ofstream(out) << yaml;
  return out;
}

// MJPEG viewers of the programme: each reads /stream.mjpg and stamps every part it
// receives against the part's X-Timestamp (the capture time, editor clock).
class Viewers {
 public:
  Viewers(int count, int port) : port_(port) {
    for (int i = 0; i < count; ++i) clients_.push_back(std::make_shared<Client>(io_, this));
  }
  void start() {
    for (auto& c : clients_) c->start(port_);
    thread_ = std::thread([this] { io_.run(); });
  }
  void stop() {
    asio::post(io_, [this] {
      for (auto& c : clients_) c->close();
    });
    io_.stop();
    if (thread_.joinable()) thread_.join();
  }
  std::vector<double> latenciesMs() {
    std::lock_guard lock(mutex_);
    return latency_ms_;
  }
  std::uint64_t parts() const { return parts_.load(); }
  int connected() const { return connected_.load(); }

 private:
  struct Client : std::enable_shared_from_this<Client> {
    Client(asio::io_context& io, Viewers* owner) : socket(io), owner(owner) {}
    void start(int port) {
      socket.async_connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)},
                           [self = shared_from_this()](const boost::system::error_code& ec) {
                             if (ec) return;
                             self->owner->connected_.fetch_add(1);
                             auto req = std::make_shared<std::string>(
                                 "GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
                             asio::async_write(
                                 self->socket, asio::buffer(*req),
                                 [self, req](const boost::system::error_code& e, std::size_t) {
                                   if (!e) self->read();
                                 });
                           });
    }
    void read() {
      socket.async_read_some(
          asio::buffer(chunk),
          [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
            if (ec) return;
            self->buffer.append(self->chunk.data(), n);
            self->parse();
            self->read();
          });
    }
    // Finds part headers, notes the latency of each part, skips its body.
    void parse() {
      for (;;) {
        if (skip > 0) {
          const std::size_t k = std::min(skip, buffer.size());
          buffer.erase(0, k);
          skip -= k;
          if (skip > 0) return;
        }
        const auto head_end = buffer.find("\r\n\r\n");
        if (head_end == std::string::npos) {
          if (buffer.size() > 65536) buffer.erase(0, buffer.size() - 1024);
          return;
        }
        const std::string head = buffer.substr(0, head_end);
        buffer.erase(0, head_end + 4);
        const auto ts = head.find("X-Timestamp: ");
        const auto cl = head.find("Content-Length: ");
        if (ts == std::string::npos || cl == std::string::npos) continue;  // the response head
        const double capture_s = std::stod(head.substr(ts + 13, head.find("\r\n", ts) - ts - 13));
        skip = std::stoul(head.substr(cl + 16, head.find("\r\n", cl) - cl - 16));
        const double now_s = static_cast<double>(roomcast::wallTimeUs()) * 1e-6;
        owner->parts_.fetch_add(1);
        std::lock_guard lock(owner->mutex_);
        owner->latency_ms_.push_back((now_s - capture_s) * 1e3);
      }
    }
    void close() {
      boost::system::error_code ec;
      socket.close(ec);
    }
    asio::ip::tcp::socket socket;
    Viewers* owner;
    std::array<char, 65536> chunk{};
    std::string buffer;
    std::size_t skip = 0;
  };

  asio::io_context io_;
  int port_;
  std::vector<std::shared_ptr<Client>> clients_;
  std::thread thread_;
  std::mutex mutex_;
  std::vector<double> latency_ms_;
  std::atomic<std::uint64_t> parts_{0};
  std::atomic<int> connected_{0};
};

using roomcast::eval::LoopbackResult;
using roomcast::eval::LoopbackRoom;
using roomcast::eval::ReportRow;

struct RunResult : LoopbackResult {
  std::vector<double> latency_ms_by_phase[2];  // --viewer-toggle-s: without, with the viewers
  std::vector<double> viewer_latency_ms;
  int viewers_connected = 0;
  std::uint64_t viewer_parts = 0;
};

RunResult runOnce(const std::string& room_file, const roomcast::RoomConfig& room_in,
                  const Options& opt, bool hints, long frames, int viewers) {
  roomcast::RoomConfig room = room_in;
  room.epipolar.enabled = hints;
  // Fewer cameras than the room has: the editor and the workers know only the first ones.
  if (opt.cameras > 0 && opt.cameras < static_cast<int>(room.cameras.size()))
    room.cameras.resize(static_cast<std::size_t>(opt.cameras));
  RunResult result;
  std::mutex mutex;
  std::atomic<int> phase{0};  // 1 while the toggled viewers are connected
  LoopbackRoom::Options lo;
  lo.enrol_seed = opt.seed;
  lo.on_programme = [&](double ms) {
    std::lock_guard lock(mutex);
    result.latency_ms_by_phase[phase.load()].push_back(ms);
  };
  LoopbackRoom loop(room, lo);
  auto& editor = loop.editor();

  // Every camera's frame 0 is due at one moment (set once all sources are built, leaving the
  // workers time to connect), so that frame k of every camera shows the same moment of the
  // scene, as in a room. Opened one after another without it, the sources ran up to 1.7 s
  // apart (their scene clocks started when each opened): the editor paired, and the
  // director compared, different moments, and frames of one number came from different times.
  std::vector<std::unique_ptr<roomcast::worker::CaptureSource>> sources;
  for (const auto& cam : room.cameras) {
    std::string error;
    const std::string uri = fmt::format("synthetic:{}?camera={}&seed={}&frames={}", room_file,
                                        cam.id, opt.seed, frames);
    auto source = roomcast::worker::createCaptureSource(uri, error);
    if (!source) throw std::runtime_error(uri + ": " + error);
    if (source->open() < 0) throw std::runtime_error(uri + ": " + source->offlineReason());
    sources.push_back(std::move(source));
  }
  const std::int64_t epoch_us = roomcast::wallTimeUs() + 1'000'000;
  if (!opt.staggered)
    for (auto& s : sources)
      if (auto* synthetic = dynamic_cast<roomcast::worker::SyntheticSource*>(s.get()))
        synthetic->startAt(epoch_us);
  for (std::size_t i = 0; i < room.cameras.size(); ++i)
    loop.addWorker(room.cameras[i].id, std::move(sources[i]));
  std::unique_ptr<Viewers> viewer_pool;
  if (viewers > 0 && opt.viewer_toggle_s <= 0) {
    viewer_pool = std::make_unique<Viewers>(viewers, editor.httpPort());
    viewer_pool->start();
  }
  // Toggled viewers: windows without and with them alternate through the run (starting
  // without), so both halves of the comparison see the same machine load and scene.
  std::atomic<bool> done{false};
  std::thread toggler;
  if (viewers > 0 && opt.viewer_toggle_s > 0)
    toggler = std::thread([&] {
      const auto window = std::chrono::duration<double>(opt.viewer_toggle_s);
      auto sleepWindow = [&] {
        const auto end = std::chrono::steady_clock::now() + window;
        while (!done.load() && std::chrono::steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
      };
      while (!done.load()) {
        sleepWindow();
        if (done.load()) break;
        Viewers pool(viewers, editor.httpPort());
        pool.start();
        phase.store(1);
        sleepWindow();
        phase.store(0);
        {
          std::lock_guard lock(mutex);
          const auto v = pool.latenciesMs();
          result.viewer_latency_ms.insert(result.viewer_latency_ms.end(), v.begin(), v.end());
          result.viewers_connected = std::max(result.viewers_connected, pool.connected());
          result.viewer_parts += pool.parts();
        }
        pool.stop();
      }
    });
  loop.startWorkers();
  const std::int64_t late_us = opt.staggered ? 0 : roomcast::wallTimeUs() - epoch_us;
  if (late_us > 0)
    spdlog::warn("The workers started {:.0f} ms after the cameras' common frame 0", late_us * 1e-3);
  else
    std::this_thread::sleep_for(std::chrono::microseconds(-late_us));
  // Rates are per second of scene time (from frame 0), CPU over the same span.
  loop.markStart();
  loop.waitWorkers();
  done.store(true);
  if (toggler.joinable()) toggler.join();
  if (viewer_pool) {
    result.viewer_latency_ms = viewer_pool->latenciesMs();
    result.viewers_connected = viewer_pool->connected();
    result.viewer_parts = viewer_pool->parts();
    viewer_pool->stop();
  }
  static_cast<LoopbackResult&>(result) = loop.finish();
  return result;
}

struct Reacquire {
  std::vector<double> frames;  // per episode (censored episodes count their whole length)
  int censored = 0;
  json episodes = json::array();
};

// After the pillar hid the head from a camera (visible < 20 % for at least 5 frames), the
// head reappears at the first frame at least half visible; re-acquired at the first frame
// the camera reports tracking within 1.5 head radii of the true centre.
Reacquire reacquisition(const RunResult& run, const std::vector<roomcast::SceneTruth>& truth) {
  Reacquire out;
  if (truth.empty()) return out;
  const std::size_t ncam = truth[0].cameras.size();
  for (std::size_t c = 0; c < ncam; ++c) {
    const std::string id = truth[0].cameras[c].camera_id;
    auto rit = run.reports.find(id);
    if (rit == run.reports.end()) continue;
    const auto& rows = rit->second;
    const std::int64_t n = static_cast<std::int64_t>(truth.size());
    std::int64_t hidden_run = 0;
    for (std::int64_t k = 0; k < n; ++k) {
      const double vis = truth[static_cast<std::size_t>(k)].cameras[c].visible_fraction;
      if (vis < 0.2) {
        ++hidden_run;
        continue;
      }
      if (hidden_run < 5 || vis < 0.5) {
        if (vis >= 0.5) hidden_run = 0;
        continue;
      }
      hidden_run = 0;
      const std::int64_t r = k;
      if (r < 30) continue;  // hidden from the start: that is acquisition, not re-acquisition
      std::int64_t found = -1, end = n;
      for (std::int64_t a = r; a < n; ++a) {
        const auto& ct = truth[static_cast<std::size_t>(a)].cameras[c];
        if (ct.visible_fraction < 0.2) {
          end = a;
          break;
        }
        auto row = rows.find(static_cast<std::uint64_t>(a));
        if (row == rows.end() || row->second.status != v1::TRACK_STATUS_TRACKING) continue;
        const double tol = 1.5 * std::max(ct.hx_px, ct.hy_px);
        if (std::hypot(row->second.x - ct.x_px, row->second.y - ct.y_px) <= tol) {
          found = a;
          break;
        }
      }
      const double frames = static_cast<double>(found >= 0 ? found - r : end - r);
      if (found < 0) ++out.censored;
      out.frames.push_back(frames);
      out.episodes.push_back(
          {{"camera", id}, {"reappears_frame", r}, {"frames", frames}, {"reacquired", found >= 0}});
    }
  }
  return out;
}

// The lock figures (eval_stats.hpp) of every camera of a run from its reports against the truth
// (a frame without a report is not tracking), and over all cameras.
json lockFigures(const RunResult& run, const std::vector<roomcast::SceneTruth>& truth, double fps) {
  json out = json::object();
  if (truth.empty()) return out;
  roomcast::eval::LockFigures all;
  json cameras = json::object();
  auto figures = [](const roomcast::eval::LockFigures& f) {
    return json{{"tracking_on_target", f.trackingOnTarget()},
                {"false_tracking_fraction", f.falseFraction()},
                {"false_tracking_s", f.falseSeconds()},
                {"longest_false_lock_s", f.longestFalseSeconds()},
                {"frames", f.frames}};
  };
  for (std::size_t c = 0; c < truth[0].cameras.size(); ++c) {
    const std::string id = truth[0].cameras[c].camera_id;
    const auto rit = run.reports.find(id);
    std::vector<roomcast::eval::LockFrame> frames;
    for (const auto& t : truth) {
      const auto& ct = t.cameras[c];
      roomcast::eval::LockFrame f;
      f.visible = ct.visible_fraction > 0;
      if (rit != run.reports.end())
        if (auto r = rit->second.find(static_cast<std::uint64_t>(t.frame));
            r != rit->second.end()) {
          f.tracking = r->second.status == v1::TRACK_STATUS_TRACKING;
          f.on_target = f.visible && roomcast::eval::onTarget(r->second.x, r->second.y, ct.x_px,
                                                              ct.y_px, ct.hx_px, ct.hy_px);
        }
      frames.push_back(f);
    }
    const roomcast::eval::LockFigures f = roomcast::eval::lockFigures(frames, fps);
    all.add(f);
    cameras[id] = figures(f);
  }
  out = figures(all);
  out["cameras"] = cameras;
  return out;
}

// One CSV row per scene frame: the ground truth (most frontal camera, each camera's face
// angle and visibility), what each camera reported for that frame (status, front rho, its
// capture time relative to the first camera's capture of the same frame), and the camera
// whose frame of that number went out in the programme. For looking at where the director
// and the truth part.
void writeTimeline(const std::string& path, const RunResult& run,
                   const std::vector<roomcast::SceneTruth>& truth) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  if (truth.empty()) return;
  std::map<std::uint64_t, std::string> programme;
  for (const auto& [cam, seq] : run.programme) programme[seq] = cam;
  out << "frame,time_s,most_frontal,programme";
  for (const auto& ct : truth[0].cameras)
    out << fmt::format(",{0}_angle_deg,{0}_face_visible,{0}_status,{0}_rho_front,{0}_dt_ms",
                       ct.camera_id);
  out << "\n";
  for (const auto& t : truth) {
    const auto k = static_cast<std::uint64_t>(t.frame);
    const auto p = programme.find(k);
    out << fmt::format("{},{:.3f},{},{}", t.frame, t.time_s, t.most_frontal_camera,
                       p == programme.end() ? "" : p->second);
    std::optional<std::int64_t> t0;
    for (const auto& ct : t.cameras) {
      out << fmt::format(",{:.1f},{:d}", ct.face_angle_deg, ct.face_visible);
      const auto rit = run.reports.find(ct.camera_id);
      const ReportRow* row = nullptr;
      if (rit != run.reports.end())
        if (auto r = rit->second.find(k); r != rit->second.end()) row = &r->second;
      if (!row) {
        out << ",,,";
        continue;
      }
      if (!t0) t0 = row->capture_time_us;
      out << fmt::format(",{},{:.3f},{:.1f}", static_cast<int>(row->status), row->rho_front,
                         static_cast<double>(row->capture_time_us - *t0) * 1e-3);
    }
    out << "\n";
  }
}

int run(const Options& opt) {
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / fmt::format("roomcast-eval-director-{}", ::getpid());
  std::filesystem::create_directories(tmp);
  const std::string room_file = roomFileWithCameras(opt.scene, opt.cameras, tmp.string());
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(room_file);
  const roomcast::SyntheticScene scene(room, opt.seed);
  const long frames = opt.frames > 0 ? opt.frames : static_cast<long>(scene.frameCount());
  std::vector<roomcast::SceneTruth> truth;
  for (long k = 0; k < frames; ++k) truth.push_back(scene.truth(k));
  const double fps = scene.fps();

  const RunResult with = runOnce(room_file, room, opt, true, frames, opt.viewers);
  RunResult without;
  if (!opt.skip_without) without = runOnce(room_file, room, opt, false, frames, 0);

  // On air vs ground truth, per programme frame after the first 2 s where some camera sees the
  // face. And whether the camera on air shows the lecturer at all (the head in its view, not
  // hidden), per programme frame after the first 2 s where some camera shows them.
  std::size_t scored = 0, frontal = 0, showable = 0, showing = 0;
  for (const auto& [cam, seq] : with.programme) {
    if (seq < static_cast<std::uint64_t>(2 * fps) || seq >= truth.size()) continue;
    bool anyone = false, this_one = false;
    for (const auto& ct : truth[seq].cameras) {
      anyone = anyone || ct.visible_fraction > 0;
      if (ct.camera_id == cam) this_one = ct.visible_fraction > 0;
    }
    if (anyone) {
      ++showable;
      if (this_one) ++showing;
    }
    const std::string& best = truth[seq].most_frontal_camera;
    if (best.empty()) continue;
    ++scored;
    if (cam == best) ++frontal;
  }
  double min_shot = -1;
  int short_shots = 0;
  for (std::size_t i = 1; i < with.cuts.size(); ++i) {
    const double s = static_cast<double>(with.cuts[i].time_us - with.cuts[i - 1].time_us) * 1e-6;
    if (min_shot < 0 || s < min_shot) min_shot = s;
    if (s < room.director.min_shot_s - 1e-6 &&
        with.cuts[i].reason.find("offline") == std::string::npos)
      ++short_shots;
  }
  if (!opt.timeline.empty()) writeTimeline(opt.timeline, with, truth);
  const Reacquire rw = reacquisition(with, truth);
  const Reacquire rwo = reacquisition(without, truth);

  json j;
  j["scene"] = opt.scene;
  j["seed"] = opt.seed;
  j["cameras"] = opt.cameras > 0 ? std::min<std::size_t>(static_cast<std::size_t>(opt.cameras),
                                                         room.cameras.size())
                                 : room.cameras.size();
  j["frames"] = scored;
  j["programme_frames"] = with.programme.size();
  j["on_most_frontal"] = scored ? static_cast<double>(frontal) / static_cast<double>(scored) : 0.0;
  j["on_camera_showing_target"] =
      showable ? static_cast<double>(showing) / static_cast<double>(showable) : 0.0;
  j["frames_target_shown"] = showable;
  j["lock"] = lockFigures(with, truth, fps);
  j["cuts"] = with.cuts.empty() ? 0 : with.cuts.size() - 1;
  j["min_shot_s"] = min_shot;
  j["shots_shorter_than_min"] = short_shots;
  j["min_shot_s_configured"] = room.director.min_shot_s;
  j["reacquire_frames_with_hints"] = percentile(rw.frames, 50);
  j["reacquire_frames_without_hints"] = opt.skip_without ? -1 : percentile(rwo.frames, 50);
  j["reacquire_episodes_with_hints"] = rw.episodes;
  j["reacquire_episodes_without_hints"] = rwo.episodes;
  j["hints_sent"] = with.hints;
  j["latency_ms_p50"] = percentile(with.latency_ms, 50);
  j["latency_ms_p99"] = percentile(with.latency_ms, 99);
  j["ingress_bytes_per_s"] =
      with.elapsed_s > 0 ? static_cast<double>(with.ingress_bytes) / with.elapsed_s : 0;
  j["cpu_cores_used"] = with.elapsed_s > 0 ? with.cpu_s / with.elapsed_s : 0;
  if (opt.viewers > 0) {
    j["viewers"] = opt.viewers;
    j["viewers_connected"] = with.viewers_connected;
    j["viewer_parts"] = with.viewer_parts;
    j["viewer_latency_ms_p50"] = percentile(with.viewer_latency_ms, 50);
    j["viewer_latency_ms_p99"] = percentile(with.viewer_latency_ms, 99);
  }
  if (opt.viewers > 0 && opt.viewer_toggle_s > 0) {
    j["viewer_toggle_s"] = opt.viewer_toggle_s;
    j["latency_ms_p50_without_viewers"] = percentile(with.latency_ms_by_phase[0], 50);
    j["latency_ms_p99_without_viewers"] = percentile(with.latency_ms_by_phase[0], 99);
    j["latency_ms_p50_with_viewers"] = percentile(with.latency_ms_by_phase[1], 50);
    j["latency_ms_p99_with_viewers"] = percentile(with.latency_ms_by_phase[1], 99);
    j["programme_frames_without_viewers"] = with.latency_ms_by_phase[0].size();
    j["programme_frames_with_viewers"] = with.latency_ms_by_phase[1].size();
  }
  json cuts = json::array();
  for (const auto& c : with.cuts)
    cuts.push_back(
        {{"t_s",
          static_cast<double>(c.time_us - (with.cuts.empty() ? 0 : with.cuts[0].time_us)) * 1e-6},
         {"from", c.from},
         {"to", c.to},
         {"reason", c.reason}});
  j["cut_list"] = cuts;
  std::filesystem::remove_all(tmp);

  if (opt.json_out) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << fmt::format("director on {} (seed {}, {} cameras, {} frames)\n", opt.scene, opt.seed,
                           room.cameras.size(), frames);
  for (const char* key :
       {"frames", "on_most_frontal", "on_camera_showing_target", "cuts", "min_shot_s",
        "shots_shorter_than_min", "reacquire_frames_with_hints", "reacquire_frames_without_hints",
        "hints_sent", "latency_ms_p50", "latency_ms_p99", "ingress_bytes_per_s", "cpu_cores_used",
        "viewers", "viewer_latency_ms_p50", "viewer_latency_ms_p99",
        "latency_ms_p99_without_viewers", "latency_ms_p99_with_viewers"})
    if (j.contains(key)) std::cout << fmt::format("  {:32} {}\n", key, j[key].dump());
  const json& lock = j["lock"];
  std::cout << fmt::format("  {:8} {:>8} {:>8} {:>8} {:>10}\n", "lock", "on_tgt", "false",
                           "false_s", "longest_s");
  auto lockRow = [](const std::string& name, const json& f) {
    std::cout << fmt::format(
        "  {:8} {:8.3f} {:8.3f} {:8.1f} {:10.1f}\n", name, f["tracking_on_target"].get<double>(),
        f["false_tracking_fraction"].get<double>(), f["false_tracking_s"].get<double>(),
        f["longest_false_lock_s"].get<double>());
  };
  for (const auto& [id, f] : lock["cameras"].items()) lockRow(id, f);
  lockRow("all", lock);
  std::cout << "  cut list:\n";
  for (const auto& c : j["cut_list"])
    std::cout << fmt::format("    {:7.2f} s  {:>6} -> {:<6} {}\n", c["t_s"].get<double>(),
                             c["from"].get<std::string>(), c["to"].get<std::string>(),
                             c["reason"].get<std::string>());
  return 0;
}

const roomcast::eval::Registrar registrar(
    "director",
    "run the real editor and workers over loopback on the synthetic classroom: best-view accuracy, "
    "cuts, re-acquisition with and without epipolar hints, latency, ingress",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto opt = std::make_shared<Options>();
      app.add_option("--scene", opt->scene, "room file of the synthetic classroom")
          ->check(CLI::ExistingFile)
          ->capture_default_str();
      app.add_option("--seed", opt->seed, "scene seed")->capture_default_str();
      app.add_flag("--json", opt->json_out, "one JSON object on stdout");
      app.add_option("--frames", opt->frames, "frames per run (default: the scene's duration)");
      app.add_option(
             "--cameras", opt->cameras,
             "run this many cameras (extra synthetic ones are added; fewer: the first ones)")
          ->check(CLI::Range(0, 8));
      app.add_option("--viewers", opt->viewers, "MJPEG viewers of /stream.mjpg during the run")
          ->check(CLI::Range(0, 500));
      app.add_flag("--staggered", opt->staggered,
                   "no common frame 0: each camera's scene clock starts when its source opens "
                   "(the behaviour before the common epoch, for comparison)");
      app.add_option("--viewer-toggle-s", opt->viewer_toggle_s,
                     "the viewers come and go in windows this long; latency is reported "
                     "without and with them (one run, same load)")
          ->check(CLI::Range(0.0, 60.0));
      app.add_flag("--skip-without-hints", opt->skip_without, "only the run with hints (faster)");
      app.add_option("--timeline", opt->timeline,
                     "write a CSV per scene frame (truth, reports, programme) of the hinted run");
      return [opt] { return run(*opt); };
    });

}  // namespace

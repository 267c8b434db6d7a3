#include "eval_loopback.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

#include "roomcast/common/auth.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/worker/latency_stats.hpp"

namespace roomcast::eval {

namespace v1 = roomcast::v1;

double frontRhoOf(const v1::TrackReport& r) {
  for (const auto& s : r.scores())
    if (s.view() == "front") return s.rho();
  return r.scores_size() > 0 ? r.scores(0).rho() : 0.0;
}

LoopbackRoom::LoopbackRoom(const RoomConfig& room, Options options)
    : options_(std::move(options)), secret_(roomcast::randomBytes(32)) {
  roomcast::editor_app::EditorApp::Options eo;
  eo.listen_port = 0;
  eo.http_port = 0;
  eo.injector = "none";
  eo.recording = false;
  eo.enrol_seed = options_.enrol_seed;
  eo.models_file = options_.models_file;
  eo.room_secret = secret_;
  eo.clock = options_.clock;
  eo.on_programme = [this](const roomcast::editor::ProgrammeFrame& f, std::int64_t out_us) {
    const double ms = static_cast<double>(out_us - f.capture_time_us) * 1e-3;
    if (options_.on_programme) options_.on_programme(ms);
    std::lock_guard lock(mutex_);
    result_.programme.emplace_back(f.camera_id, f.seq);
    result_.latency_ms.push_back(ms);
  };
  eo.on_report = [this](const v1::TrackReport& r) {
    if (options_.on_report) options_.on_report(r);
    const std::int64_t now = options_.clock ? options_.clock().wall_us : roomcast::wallTimeUs();
    std::lock_guard lock(mutex_);
    result_.reports[r.camera_id()][r.seq()] = ReportRow{r.status(),
                                                        r.estimate().x_px(),
                                                        r.estimate().y_px(),
                                                        r.hint_applied(),
                                                        frontRhoOf(r),
                                                        r.capture_time_us(),
                                                        now};
  };
  editor_ = std::make_unique<roomcast::editor_app::EditorApp>(room, eo);
  if (auto err = editor_->start(); !err.empty()) throw std::runtime_error(err);
}

LoopbackRoom::~LoopbackRoom() {
  if (!finished_) {
    for (auto& [id, w] : workers_) w->stop();
    editor_->stop();
  }
}

void LoopbackRoom::addWorker(const std::string& camera_id,
                             std::unique_ptr<roomcast::worker::CaptureSource> source) {
  roomcast::worker::WorkerOptions wo;
  wo.camera_id = camera_id;
  roomcast::worker::Uplink::Params up;
  up.host = "127.0.0.1";
  up.port = static_cast<std::uint16_t>(editor_->port());
  up.camera_id = camera_id;
  up.secret = secret_;
  if (options_.clock) {
    // The editor's clock is not the wall clock once the run starts: the offset measured at
    // connect (both clocks still the wall's) is kept, and silence is not an editor gone.
    up.clock_interval_s = 1e6;
    up.idle_timeout_s = 3600;
  }
  wo.uplink = up;
  workers_.emplace_back(camera_id,
                        std::make_unique<roomcast::worker::Worker>(wo, std::move(source)));
}

void LoopbackRoom::startWorkers() {
  for (auto& [id, w] : workers_) w->start();
  markStart();
}

void LoopbackRoom::markStart() {
  t0_mono_us_ = roomcast::monotonicUs();
  cpu0_s_ = roomcast::worker::processCpuSeconds();
}

void LoopbackRoom::waitWorkers() {
  for (auto& [id, w] : workers_) w->wait();
  std::lock_guard lock(mutex_);
  result_.elapsed_s = static_cast<double>(roomcast::monotonicUs() - t0_mono_us_) * 1e-6;
  result_.cpu_s = roomcast::worker::processCpuSeconds() - cpu0_s_;
}

LoopbackResult LoopbackRoom::finish() {
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last reports in flight
  auto& core = editor_->core();
  for (const auto& m : core.cameraMetrics(roomcast::editor::EditorTime::now()))
    result_.hints_per_camera[m.id] = m.counters.hints_sent;
  result_.cuts = core.cuts();
  result_.ingress_bytes = core.counters().ingress_bytes;
  result_.hints = core.counters().hints_sent;
  for (auto& [id, w] : workers_) {
    w->stop();
    result_.frames_dropped[id] = w->framesDropped();
    result_.frames_processed[id] = w->framesProcessed();
  }
  core.tick(roomcast::editor::EditorTime::now());  // count the bytes of the last moments
  result_.ingress_bytes = std::max(result_.ingress_bytes, core.counters().ingress_bytes);
  result_.rejected_values = core.counters().rejected_values;
  editor_->stop();
  finished_ = true;
  std::lock_guard lock(mutex_);
  return result_;
}

}  // namespace roomcast::eval

#pragma once
// The evals' room in one process: the real editor (EditorApp: core, Asio server, HTTP output)
// and one real worker (roomcast::worker::Worker) per camera over loopback TCP, each worker
// proving the room secret before its hello, as in a room. What every report, programme frame
// and cut was is collected for the figures. `roomcast-eval director` runs it on the synthetic
// classroom, `roomcast-eval room` on video files.
//
// Lifecycle: construct (starts the editor; throws when it cannot), addWorker() per camera with
// an opened source, startWorkers(), then waitWorkers() returns when every source has ended,
// and finish() stops everything and returns the result. Observers run on the editor's io
// thread. One thread drives it.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "roomcast/common/room_config.hpp"
#include "roomcast/editor_app/editor_app.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/worker.hpp"

namespace roomcast::eval {

// One report as the editor accepted it.
struct ReportRow {
  roomcast::v1::TrackStatus status = roomcast::v1::TRACK_STATUS_UNSPECIFIED;
  double x = 0, y = 0;
  bool hint_applied = false;
  double rho_front = 0;
  std::int64_t capture_time_us = 0;
  std::int64_t received_us = 0;  // editor wall clock when it was accepted
};

// rho of the report's estimate against the front model (else the first model; 0 without).
double frontRhoOf(const roomcast::v1::TrackReport& r);

struct LoopbackResult {
  std::map<std::string, std::map<std::uint64_t, ReportRow>> reports;  // camera -> seq -> row
  std::vector<std::pair<std::string, std::uint64_t>> programme;       // (camera, seq) per frame out
  std::vector<double> latency_ms;                                     // capture -> programme out
  std::vector<roomcast::editor::Cut> cuts;
  double elapsed_s = 0;  // from startWorkers() (or markStart()) to the end of waitWorkers()
  double cpu_s = 0;      // process CPU over the same span
  std::uint64_t ingress_bytes = 0;
  std::uint64_t hints = 0;
  std::map<std::string, std::uint64_t> hints_per_camera;
  std::map<std::string, std::uint64_t> frames_dropped;  // by each worker's tracking slot
  std::map<std::string, std::uint64_t> frames_processed;
  std::uint64_t rejected_values = 0;  // the editor's count of bad values (e.g. a calibration)
};

class LoopbackRoom {
 public:
  struct Options {
    std::string models_file;       // overrides tracker.models ("" = the room's)
    std::uint64_t enrol_seed = 1;  // synthetic rooms without models
    // Called for every programme frame with its latency (ms), before it is recorded.
    std::function<void(double latency_ms)> on_programme;
    // Called for every report the editor accepted (on its io thread, under its lock).
    std::function<void(const roomcast::v1::TrackReport&)> on_report;
    // The editor's clock (empty: the real clocks). With a clock of its own the workers
    // synchronise theirs only at connect (clock_interval_s), and wait long for the editor.
    roomcast::editor::EditorClock clock;
  };

  LoopbackRoom(const RoomConfig& room, Options options);
  ~LoopbackRoom();
  LoopbackRoom(const LoopbackRoom&) = delete;
  LoopbackRoom& operator=(const LoopbackRoom&) = delete;

  roomcast::editor_app::EditorApp& editor() { return *editor_; }
  // A worker for `camera_id` on `source` (opened), connected to the editor.
  void addWorker(const std::string& camera_id,
                 std::unique_ptr<roomcast::worker::CaptureSource> source);
  void startWorkers();
  // Restarts the span the rates are measured over (e.g. at the cameras' common frame 0).
  void markStart();
  void waitWorkers();
  // Stops workers and editor; what the run did.
  LoopbackResult finish();

 private:
  Options options_;
  std::string secret_;
  std::mutex mutex_;
  LoopbackResult result_;
  std::unique_ptr<roomcast::editor_app::EditorApp> editor_;
  std::vector<std::pair<std::string, std::unique_ptr<roomcast::worker::Worker>>> workers_;
  std::int64_t t0_mono_us_ = 0;
  double cpu0_s_ = 0;
  bool finished_ = false;
};

}  // namespace roomcast::eval

#pragma once
// CameraRegistry: the ingest side of the editor. Keeps, for every camera of the room, what
// its worker last said: the hello, the latest TrackReport (and a short history so reports
// of different cameras taken at the same moment can be paired), the latest thumbnail and
// full frame (JPEG bytes, shared and never copied), the worker's CameraStatus, measured
// report rate, and counters. Every incoming value is validated first: NaN, infinite or
// absurd values reject the whole message, which is counted (nothing half-applied). An image's
// JPEG header is read (readJpegHeader) before anything decodes or relays it: one whose size is
// not the frame's, or is larger than the camera's hello announced or than max_image_pixels, is
// rejected and counted (images_rejected).
//
// Status of a camera, as the dashboard shows it: offline (with the reason: never
// connected, disconnected, no reports, or the worker's own offline reason), degraded (the
// worker says so, or its reports are late, lossy or well below its announced rate), or
// online.
//
// Pure bookkeeping, no sockets or threads; times are editor-time microseconds passed in.
// Not thread-safe: the editor guards it with its own mutex.

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <roomcast/proto/roomcast.pb.h>

#include "roomcast/common/jpeg_header.hpp"

namespace roomcast::editor {

enum class CameraState { Offline, Online, Degraded };
const char* toString(CameraState state);

struct JpegFrame {
  std::shared_ptr<const std::string> jpeg;
  std::uint64_t seq = 0;
  std::int64_t capture_time_us = 0;
  std::int64_t received_us = 0;
  int width_px = 0, height_px = 0;
};

struct CameraCounters {
  std::uint64_t reports = 0;
  std::uint64_t reports_rejected = 0;
  std::uint64_t thumbnails = 0;
  std::uint64_t full_frames = 0;
  std::uint64_t head_crops = 0;
  std::uint64_t frames_rejected = 0;
  // Of those: the JPEG header unreadable, of another size than the frame says, larger than
  // the camera announced in its hello or than max_image_pixels (never decoded, never relayed).
  std::uint64_t images_rejected = 0;
  std::uint64_t connects = 0;
  std::uint64_t hints_sent = 0;
  std::uint64_t bytes_in = 0;  // wire bytes, maintained by the session layer
};

struct CameraEntry {
  std::string id;
  bool connected = false;
  std::string offline_reason = "never connected";
  std::optional<roomcast::v1::WorkerHello> hello;
  std::optional<roomcast::v1::CameraStatus> worker_status;
  std::deque<roomcast::v1::TrackReport> history;  // newest last
  std::deque<std::int64_t> arrival_delay_us;      // receive time - capture time, newest last
  std::int64_t last_report_received_us = 0;
  std::optional<JpegFrame> thumbnail;
  std::optional<JpegFrame> full;
  CameraCounters counters;

  const roomcast::v1::TrackReport* latest() const {
    return history.empty() ? nullptr : &history.back();
  }
};

struct CameraHealth {
  CameraState state = CameraState::Offline;
  std::string reason;        // why offline or degraded; empty when online
  double fps = 0;            // measured report rate over the last second
  double report_age_s = -1;  // since the latest report was received; -1 none
  double delay_ms_p50 = 0;   // capture -> received at the editor
};

class CameraRegistry {
 public:
  struct Params {
    std::size_t history = 90;     // reports kept per camera (3 s at 30 fps)
    double stale_s = 1.0;         // no report for this long: offline ("no reports")
    double late_ms = 250;         // median arrival delay above this: degraded ("late")
    double lossy_fraction = 0.2;  // worker drops above this fraction: degraded ("lossy")
    double slow_fraction = 0.5;   // measured fps below this x announced: degraded
    double absurd_clock_s = 60;   // capture time this far from now: rejected
    std::uint64_t max_image_pixels = kDefaultMaxImagePixels;  // editor.max_image_pixels
  };

  CameraRegistry(Params params, const std::vector<std::string>& camera_ids);

  bool known(const std::string& id) const { return cameras_.count(id) > 0; }
  const std::vector<std::string>& ids() const { return ids_; }
  const CameraEntry* entry(const std::string& id) const;
  CameraEntry* entry(const std::string& id);

  // A worker said hello. Returns "" or why it is refused (unknown camera, bad values, the
  // camera already has a worker).
  std::string connect(const roomcast::v1::WorkerHello& hello, std::int64_t now_us);
  void disconnect(const std::string& id, const std::string& reason);

  // Each returns "" when accepted, else why the message was rejected (and counts it).
  std::string addReport(const std::string& id, const roomcast::v1::TrackReport& report,
                        std::int64_t now_us);
  std::string addFrame(const std::string& id, const roomcast::v1::Frame& frame,
                       std::int64_t now_us);
  std::string addStatus(const std::string& id, const roomcast::v1::CameraStatus& status);

  CameraHealth health(const std::string& id, std::int64_t now_us) const;

  // For every connected camera, its report taken closest to `ref_us`, if within
  // `window_us` (reports of the same moment). Cameras without one are left out.
  std::vector<const roomcast::v1::TrackReport*> momentAt(std::int64_t ref_us,
                                                         std::int64_t window_us) const;
  // The newest capture time over all connected cameras (0 when none).
  std::int64_t newestCaptureUs() const;

  std::uint64_t rejectedTotal() const;

 private:
  Params params_;
  std::vector<std::string> ids_;
  std::map<std::string, CameraEntry> cameras_;
};

// Value checks shared by the registry and its tests: "" or what is wrong.
std::string validateReport(const roomcast::v1::TrackReport& report);
std::string validateFrame(const roomcast::v1::Frame& frame);
std::string validateHello(const roomcast::v1::WorkerHello& hello);
// The frame's JPEG header against the frame's own size, the size `hello` announced (0: not
// announced) and max_pixels: "" or why the image is refused.
std::string validateImage(const roomcast::v1::Frame& frame, const roomcast::v1::WorkerHello* hello,
                          std::uint64_t max_pixels);

// rho of a report's E[S] against the front model ("front"; else the first model; 0 without).
double frontRho(const roomcast::v1::TrackReport& report);

}  // namespace roomcast::editor

#include "roomcast/editor/camera_registry.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace roomcast::editor {

namespace v1 = roomcast::v1;

const char* toString(CameraState state) {
  switch (state) {
    case CameraState::Offline:
      return "offline";
    case CameraState::Online:
      return "online";
    case CameraState::Degraded:
      return "degraded";
  }
  return "?";
}

namespace {

constexpr std::uint32_t kMaxImageSide = 16384;
constexpr int kMaxRepeated = 64;
constexpr std::size_t kMaxIdBytes = 128;

bool inRange(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

std::string checkPosition(const char* what, double x, double y, double hx, double hy, double w,
                          double h) {
  // Estimates may leave the image a little (a head entering); more than a frame away is absurd.
  if (!inRange(x, -w, 2 * w) || !inRange(y, -h, 2 * h))
    return fmt::format("{} centre ({}, {}) is not finite or far outside the {}x{} image", what, x,
                       y, w, h);
  if (!inRange(hx, 0, 2 * w) || !inRange(hy, 0, 2 * h))
    return fmt::format("{} half axes ({}, {}) are not finite or absurd", what, hx, hy);
  return {};
}

}  // namespace

std::string validateHello(const v1::WorkerHello& hello) {
  if (hello.camera_id().empty()) return "empty camera_id";
  if (hello.camera_id().size() > kMaxIdBytes) return "camera_id too long";
  if (hello.width_px() > kMaxImageSide || hello.height_px() > kMaxImageSide)
    return fmt::format("absurd frame size {}x{}", hello.width_px(), hello.height_px());
  if (!inRange(hello.fps(), 0, 1000)) return fmt::format("absurd fps {}", hello.fps());
  return {};
}

std::string validateReport(const v1::TrackReport& r) {
  if (!v1::TrackStatus_IsValid(r.status()))
    return fmt::format("unknown status {}", static_cast<int>(r.status()));
  if (r.width_px() > kMaxImageSide || r.height_px() > kMaxImageSide)
    return fmt::format("absurd frame size {}x{}", r.width_px(), r.height_px());
  const double w = r.width_px() ? r.width_px() : kMaxImageSide;
  const double h = r.height_px() ? r.height_px() : kMaxImageSide;
  const auto& e = r.estimate();
  if (auto err = checkPosition("estimate", e.x_px(), e.y_px(), e.hx_px(), e.hy_px(), w, h);
      !err.empty())
    return err;
  if (!inRange(e.vx_px(), -w, w) || !inRange(e.vy_px(), -h, h))
    return "estimate velocity not finite or absurd";
  if (!inRange(e.scale_rate(), -10, 10)) return "estimate scale_rate not finite or absurd";
  if (r.hypotheses_size() > kMaxRepeated) return "too many hypotheses";
  for (const auto& hyp : r.hypotheses()) {
    if (auto err =
            checkPosition("hypothesis", hyp.x_px(), hyp.y_px(), hyp.hx_px(), hyp.hy_px(), w, h);
        !err.empty())
      return err;
    if (!inRange(hyp.weight(), 0, 1.001) || !inRange(hyp.rho(), 0, 1.001))
      return "hypothesis weight or rho outside [0, 1]";
  }
  if (r.scores_size() > kMaxRepeated) return "too many model scores";
  for (const auto& s : r.scores()) {
    if (s.view().size() > kMaxIdBytes) return "model view name too long";
    if (!inRange(s.rho(), 0, 1.001) || !inRange(s.rho_smoothed(), 0, 1.001))
      return fmt::format("rho of model '{}' not finite or outside [0, 1]", s.view());
  }
  if (!inRange(r.appearance_threshold(), -1, 2)) return "appearance_threshold not finite or absurd";
  if (!inRange(r.found_fraction(), 0, 1.001)) return "found_fraction outside [0, 1]";
  if (!inRange(r.processing_ms(), 0, 60000)) return "processing_ms not finite or absurd";
  if (!inRange(r.geometry_distance_m(), -1.001, 1000.001))
    return "geometry_distance_m not finite or outside [-1, 1000]";
  if (!inRange(r.person_evidence(), -1.001, 1.001))
    return "person_evidence not finite or outside [-1, 1]";
  if (!inRange(r.evidence_age_s(), 0, 1e6)) return "evidence_age_s not finite or negative";
  return {};
}

std::string validateFrame(const v1::Frame& f) {
  if (f.kind() != v1::FRAME_KIND_THUMBNAIL && f.kind() != v1::FRAME_KIND_FULL &&
      f.kind() != v1::FRAME_KIND_HEAD_CROP)
    return "unknown frame kind";
  if (f.width_px() == 0 || f.height_px() == 0 || f.width_px() > kMaxImageSide ||
      f.height_px() > kMaxImageSide)
    return fmt::format("absurd frame size {}x{}", f.width_px(), f.height_px());
  if (f.kind() == v1::FRAME_KIND_HEAD_CROP) {
    if (f.full_width_px() == 0 || f.full_height_px() == 0 || f.full_width_px() > kMaxImageSide ||
        f.full_height_px() > kMaxImageSide)
      return fmt::format("absurd full frame size {}x{} of a head crop", f.full_width_px(),
                         f.full_height_px());
    if (static_cast<std::uint64_t>(f.offset_x_px()) + f.width_px() > f.full_width_px() ||
        static_cast<std::uint64_t>(f.offset_y_px()) + f.height_px() > f.full_height_px())
      return fmt::format("head crop {}x{} at ({}, {}) outside its {}x{} frame", f.width_px(),
                         f.height_px(), f.offset_x_px(), f.offset_y_px(), f.full_width_px(),
                         f.full_height_px());
  }
  // A baseline JPEG starts with SOI (FF D8).
  if (f.jpeg().size() < 4 || static_cast<unsigned char>(f.jpeg()[0]) != 0xFF ||
      static_cast<unsigned char>(f.jpeg()[1]) != 0xD8)
    return "not a JPEG image";
  return {};
}

std::string validateImage(const v1::Frame& f, const v1::WorkerHello* hello,
                          std::uint64_t max_pixels) {
  JpegHeader h;
  // The camera's size bounds every image of it: a full frame, a thumbnail, the frame a head
  // crop was cut from (validateFrame keeps a crop inside that).
  const int cam_w = hello ? static_cast<int>(hello->width_px()) : 0;
  const int cam_h = hello ? static_cast<int>(hello->height_px()) : 0;
  if (auto err = checkJpegSize(f.jpeg(), cam_w, cam_h, max_pixels, &h); !err.empty()) {
    if (err.find("larger than") != std::string::npos) err += " (the camera's announced size)";
    return err;
  }
  if (f.kind() == v1::FRAME_KIND_HEAD_CROP &&
      ((cam_w > 0 && f.full_width_px() > static_cast<std::uint32_t>(cam_w)) ||
       (cam_h > 0 && f.full_height_px() > static_cast<std::uint32_t>(cam_h))))
    return fmt::format("head crop of a {}x{} frame, larger than the camera's announced {}x{}",
                       f.full_width_px(), f.full_height_px(), cam_w, cam_h);
  if (static_cast<std::uint32_t>(h.width_px) != f.width_px() ||
      static_cast<std::uint32_t>(h.height_px) != f.height_px())
    return fmt::format("JPEG header declares {}x{}, the frame says {}x{}", h.width_px, h.height_px,
                       f.width_px(), f.height_px());
  return {};
}

CameraRegistry::CameraRegistry(Params params, const std::vector<std::string>& camera_ids)
    : params_(params), ids_(camera_ids) {
  for (const auto& id : ids_) cameras_[id].id = id;
}

const CameraEntry* CameraRegistry::entry(const std::string& id) const {
  auto it = cameras_.find(id);
  return it == cameras_.end() ? nullptr : &it->second;
}

CameraEntry* CameraRegistry::entry(const std::string& id) {
  auto it = cameras_.find(id);
  return it == cameras_.end() ? nullptr : &it->second;
}

std::string CameraRegistry::connect(const v1::WorkerHello& hello, std::int64_t now_us) {
  if (auto err = validateHello(hello); !err.empty()) return err;
  CameraEntry* e = entry(hello.camera_id());
  if (!e) return fmt::format("camera '{}' is not in the room file", hello.camera_id());
  if (e->connected) return fmt::format("camera '{}' already has a worker", hello.camera_id());
  e->connected = true;
  e->offline_reason.clear();
  e->hello = hello;
  e->worker_status.reset();
  e->history.clear();
  e->arrival_delay_us.clear();
  e->full.reset();
  e->last_report_received_us = now_us;  // "no reports" counts from the hello
  ++e->counters.connects;
  return {};
}

void CameraRegistry::disconnect(const std::string& id, const std::string& reason) {
  CameraEntry* e = entry(id);
  if (!e) return;
  e->connected = false;
  e->offline_reason = reason.empty() ? "disconnected" : "disconnected: " + reason;
  e->full.reset();
}

std::string CameraRegistry::addReport(const std::string& id, const v1::TrackReport& report,
                                      std::int64_t now_us) {
  CameraEntry* e = entry(id);
  if (!e) return "unknown camera";
  std::string err = validateReport(report);
  if (err.empty() && std::abs(static_cast<double>(report.capture_time_us() - now_us)) >
                         params_.absurd_clock_s * 1e6)
    err = fmt::format("capture time {:.1f} s away from the editor clock",
                      static_cast<double>(report.capture_time_us() - now_us) * 1e-6);
  if (!err.empty()) {
    ++e->counters.reports_rejected;
    return err;
  }
  ++e->counters.reports;
  e->history.push_back(report);
  if (e->history.back().camera_id().empty()) e->history.back().set_camera_id(id);
  while (e->history.size() > params_.history) e->history.pop_front();
  e->arrival_delay_us.push_back(now_us - report.capture_time_us());
  while (e->arrival_delay_us.size() > 30) e->arrival_delay_us.pop_front();
  e->last_report_received_us = now_us;
  return {};
}

std::string CameraRegistry::addFrame(const std::string& id, const v1::Frame& frame,
                                     std::int64_t now_us) {
  CameraEntry* e = entry(id);
  if (!e) return "unknown camera";
  if (auto err = validateFrame(frame); !err.empty()) {
    ++e->counters.frames_rejected;
    return err;
  }
  if (auto err = validateImage(frame, e->hello ? &*e->hello : nullptr, params_.max_image_pixels);
      !err.empty()) {
    ++e->counters.frames_rejected;
    ++e->counters.images_rejected;
    return err;
  }
  JpegFrame jf;
  jf.jpeg = std::make_shared<const std::string>(frame.jpeg());
  jf.seq = frame.seq();
  jf.capture_time_us = frame.capture_time_us();
  jf.received_us = now_us;
  jf.width_px = static_cast<int>(frame.width_px());
  jf.height_px = static_cast<int>(frame.height_px());
  if (frame.kind() == v1::FRAME_KIND_HEAD_CROP) {
    ++e->counters.head_crops;  // not kept here: the core hands it to the head-pose service
  } else if (frame.kind() == v1::FRAME_KIND_FULL) {
    ++e->counters.full_frames;
    e->full = std::move(jf);
  } else {
    ++e->counters.thumbnails;
    e->thumbnail = std::move(jf);
  }
  return {};
}

std::string CameraRegistry::addStatus(const std::string& id, const v1::CameraStatus& status) {
  CameraEntry* e = entry(id);
  if (!e) return "unknown camera";
  if (!v1::SourceState_IsValid(status.state()) || !inRange(status.fps(), 0, 1000) ||
      status.reason().size() > 1024) {
    ++e->counters.reports_rejected;
    return "camera status with bad values";
  }
  e->worker_status = status;
  return {};
}

CameraHealth CameraRegistry::health(const std::string& id, std::int64_t now_us) const {
  CameraHealth h;
  const CameraEntry* e = entry(id);
  if (!e) {
    h.reason = "unknown camera";
    return h;
  }
  if (!e->history.empty()) {
    h.report_age_s = static_cast<double>(now_us - e->last_report_received_us) * 1e-6;
    const std::int64_t newest = e->history.back().capture_time_us();
    std::size_t n = 0;
    std::int64_t oldest = newest;
    for (auto it = e->history.rbegin(); it != e->history.rend(); ++it) {
      if (newest - it->capture_time_us() > 1'000'000) break;
      oldest = it->capture_time_us();
      ++n;
    }
    if (n >= 2 && newest > oldest)
      h.fps = static_cast<double>(n - 1) * 1e6 / static_cast<double>(newest - oldest);
  }
  if (!e->arrival_delay_us.empty()) {
    std::vector<std::int64_t> d(e->arrival_delay_us.begin(), e->arrival_delay_us.end());
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    h.delay_ms_p50 = static_cast<double>(d[d.size() / 2]) * 1e-3;
  }
  if (!e->connected) {
    h.reason = e->offline_reason;
    return h;
  }
  if (e->worker_status && e->worker_status->state() == v1::SOURCE_STATE_OFFLINE) {
    h.reason = e->worker_status->reason().empty() ? "worker reports its source offline"
                                                  : e->worker_status->reason();
    return h;
  }
  const double silent_s = static_cast<double>(now_us - e->last_report_received_us) * 1e-6;
  if (silent_s > params_.stale_s) {
    h.reason = fmt::format("no reports for {:.1f} s", silent_s);
    return h;
  }
  h.state = CameraState::Online;
  if (e->worker_status && e->worker_status->state() == v1::SOURCE_STATE_DEGRADED) {
    h.state = CameraState::Degraded;
    h.reason =
        e->worker_status->reason().empty() ? "worker reports degraded" : e->worker_status->reason();
  } else if (h.delay_ms_p50 > params_.late_ms) {
    h.state = CameraState::Degraded;
    h.reason = fmt::format("late: reports arrive {:.0f} ms after capture", h.delay_ms_p50);
  } else if (e->history.size() >= 2) {
    const auto& a = e->history.front();
    const auto& b = e->history.back();
    const double dropped =
        static_cast<double>(b.frames_dropped()) - static_cast<double>(a.frames_dropped());
    const double frames = static_cast<double>(b.seq()) - static_cast<double>(a.seq());
    const double announced = e->hello ? e->hello->fps() : 0;
    if (dropped > 0 && frames + dropped > 0 &&
        dropped / (frames + dropped) > params_.lossy_fraction) {
      h.state = CameraState::Degraded;
      h.reason = fmt::format("lossy: the worker dropped {:.0f}% of its frames",
                             100 * dropped / (frames + dropped));
    } else if (announced > 0 && e->history.size() >= 10 && h.fps > 0 &&
               h.fps < params_.slow_fraction * announced) {
      h.state = CameraState::Degraded;
      h.reason = fmt::format("slow: {:.1f} reports/s of {:.0f} announced", h.fps, announced);
    }
  }
  return h;
}

std::vector<const v1::TrackReport*> CameraRegistry::momentAt(std::int64_t ref_us,
                                                             std::int64_t window_us) const {
  std::vector<const v1::TrackReport*> out;
  for (const auto& id : ids_) {
    const CameraEntry& e = cameras_.at(id);
    if (!e.connected) continue;
    const v1::TrackReport* best = nullptr;
    std::int64_t best_d = 0;
    for (auto it = e.history.rbegin(); it != e.history.rend(); ++it) {
      const std::int64_t d = std::abs(it->capture_time_us() - ref_us);
      if (!best || d < best_d) {
        best = &*it;
        best_d = d;
      }
      if (it->capture_time_us() < ref_us - window_us) break;  // older ones are further away
    }
    if (best && best_d <= window_us) out.push_back(best);
  }
  return out;
}

std::int64_t CameraRegistry::newestCaptureUs() const {
  std::int64_t newest = 0;
  for (const auto& [id, e] : cameras_)
    if (e.connected && !e.history.empty())
      newest = std::max(newest, e.history.back().capture_time_us());
  return newest;
}

std::uint64_t CameraRegistry::rejectedTotal() const {
  std::uint64_t n = 0;
  for (const auto& [id, e] : cameras_)
    n += e.counters.reports_rejected + e.counters.frames_rejected;
  return n;
}

double frontRho(const v1::TrackReport& r) {
  for (const auto& s : r.scores())
    if (s.view() == "front") return s.rho();
  return r.scores_size() > 0 ? r.scores(0).rho() : 0.0;
}

}  // namespace roomcast::editor

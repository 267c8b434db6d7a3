#include "roomcast/worker/worker.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/protocol.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/person_detector.hpp"
#include "roomcast/tracking/reinit_hint.hpp"
#include "roomcast/worker/worker_protocol.hpp"

namespace roomcast::worker {

namespace {

std::string viewsOf(const std::vector<tracking::TargetModel>& models) {
  std::string s;
  for (const auto& m : models) s += (s.empty() ? "" : ", ") + m.view;
  return s;
}

bool sameParams(const tracking::Tracker::Params& a, const tracking::Tracker::Params& b) {
  return tracking::toProto(a).SerializeAsString() == tracking::toProto(b).SerializeAsString() &&
         a.num_particles == b.num_particles;
}

}  // namespace

Worker::Worker(WorkerOptions options, std::unique_ptr<CaptureSource> source)
    : options_(std::move(options)),
      source_(std::move(source)),
      thumbnail_width_px_(options_.thumbnail_width_px),
      jpeg_quality_(options_.jpeg_quality),
      report_hypotheses_(options_.report_hypotheses),
      thumbnail_fps_(options_.thumbnail_fps) {
  info_ = source_->info();
  if (options_.uplink) {
    Uplink::Handlers h;
    h.on_config = [this](const v1::WorkerConfig& c) {
      std::lock_guard lock(pending_mutex_);
      pending_config_ = c;
    };
    h.on_hint = [this](const v1::ReinitHint& hint) {
      std::lock_guard lock(pending_mutex_);
      pending_hint_ = hint;  // the newest hint wins
    };
    h.on_model_sample = [this](const v1::ModelSample& s) {
      std::lock_guard lock(pending_mutex_);
      if (pending_samples_.size() >= 8) pending_samples_.erase(pending_samples_.begin());
      pending_samples_.push_back(s);  // answered on the next frame (answerModelSamples)
    };
    h.on_stream_control = [this](const v1::StreamControl& c) {
      full_max_fps_.store(c.max_fps());
      if (c.jpeg_quality() > 0) full_quality_.store(static_cast<int>(c.jpeg_quality()));
      if (c.full_frames() != full_frames_.load()) {
        spdlog::info(
            "Editor {} full frames ({}){}", c.full_frames() ? "wants" : "no longer wants",
            c.reason().empty() ? "no reason given" : c.reason(),
            c.full_frames() && info_.jpeg_passthrough ? ": forwarding the camera's JPEG" : "");
      }
      full_frames_.store(c.full_frames());
      if (!c.full_frames()) full_slot_.clear();
      head_crop_fps_.store(c.head_crop_fps());
      head_crop_scale_.store(c.head_crop_scale() > 0 ? c.head_crop_scale() : 2.0);
      if (c.head_crops() != head_crops_.load())
        spdlog::info(
            "Editor {} head crops ({}){}", c.head_crops() ? "wants" : "no longer wants",
            c.reason().empty() ? "no reason given" : c.reason(),
            c.head_crops()
                ? fmt::format(": {:.1f} x the head, {} per s", head_crop_scale_.load(),
                              c.head_crop_fps() > 0 ? fmt::format("{:.0f}", c.head_crop_fps())
                                                    : std::string("every frame"))
                : std::string());
      head_crops_.store(c.head_crops());
    };
    h.on_session = [this](bool up) {
      if (!up) {
        // No consumer any more: stop encoding until a new session asks again.
        full_frames_.store(false);
        head_crops_.store(false);
        full_slot_.clear();
      }
    };
    h.camera_status = [this] { return cameraStatus(); };
    uplink_ = std::make_unique<Uplink>(*options_.uplink, std::move(h));
    uplink_->setHello(hello());
  }
}

Worker::~Worker() {
  stop();
}

v1::WorkerHello Worker::hello() const {
  v1::WorkerHello hello;
  hello.set_protocol_version(kProtocolVersion);
  hello.set_camera_id(options_.camera_id);
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  hello.set_hostname(host);
  hello.set_software_version("roomcast-worker 0.1.0");
  hello.set_source_uri(info_.uri);
  hello.set_width_px(static_cast<std::uint32_t>(info_.width_px));
  hello.set_height_px(static_cast<std::uint32_t>(info_.height_px));
  hello.set_fps(static_cast<float>(info_.fps));
  hello.set_jpeg_passthrough(info_.jpeg_passthrough);
  hello.set_has_pan_tilt(info_.has_pan_tilt);
  return hello;
}

void Worker::start() {
  if (started_.exchange(true)) return;
  if (!options_.report_file.empty()) {
    report_out_.open(options_.report_file, std::ios::out | std::ios::trunc);
    if (!report_out_) throw std::runtime_error("cannot write report file " + options_.report_file);
  }
  active_params_ = options_.tracker_params;
  if (!options_.local_models.empty()) {
    rebuildTracker(options_.tracker_params, options_.local_models, "--model");
    if (tracker_ && options_.start_ellipse) {
      const tracking::Ellipse& e = *options_.start_ellipse;
      tracker_->initAround({e}, 0.15 * e.hx);
      spdlog::info("Tracker of {} starts around {:.1f},{:.1f} (half axes {:.1f} x {:.1f})",
                   options_.camera_id, e.x, e.y, e.hx, e.hy);
    }
  }
  if (!options_.auto_enrol_file.empty() && options_.local_models.empty()) {
    // Throws when a cascade is missing: the caller reports it as misuse.
    enroller_ =
        std::make_unique<tracking::AutoEnroller>(tracking::AutoEnrolParams{}, active_params_);
    enrolling_.store(true);
    spdlog::info("Automatic enrolment on {}: looking for a frontal face; models go to {}",
                 options_.camera_id, options_.auto_enrol_file);
  }
  start_mono_us_ = monotonicUs();
  start_cpu_s_ = processCpuSeconds();
  if (uplink_) uplink_->start();
  tracking_thread_ = std::thread([this] { trackingLoop(); });
  if (uplink_) encoder_thread_ = std::thread([this] { encoderLoop(); });
  if (enroller_) enrolment_thread_ = std::thread([this] { enrolmentLoop(); });
  detector_thread_ = std::thread([this] { detectorLoop(); });
  capture_thread_ = std::thread([this] { captureLoop(); });
}

void Worker::requestStop() {
  stop_.store(true);
  // Taking each mutex once orders the store before a waiter's predicate check.
  { std::lock_guard lock(wait_mutex_); }
  { std::lock_guard lock(stop_mutex_); }
  { std::lock_guard lock(detect_mutex_); }
  wait_cv_.notify_all();
  stop_cv_.notify_all();
  detect_cv_.notify_all();
}

void Worker::wait() {
  std::unique_lock lock(wait_mutex_);
  const auto done = [&] { return finished_.load() || stop_.load(); };
  if (options_.duration_s > 0) {
    wait_cv_.wait_for(lock, std::chrono::duration<double>(options_.duration_s), done);
  } else {
    wait_cv_.wait(lock, done);
  }
}

void Worker::stop() {
  if (!started_.load()) return;
  requestStop();
  if (capture_thread_.joinable()) capture_thread_.join();
  if (tracking_thread_.joinable()) tracking_thread_.join();
  if (encoder_thread_.joinable()) encoder_thread_.join();
  if (enrolment_thread_.joinable()) enrolment_thread_.join();
  if (detector_thread_.joinable()) detector_thread_.join();
  if (end_mono_us_.load() == 0) {
    end_mono_us_.store(monotonicUs());
    end_cpu_s_.store(processCpuSeconds());
  }
  if (uplink_) uplink_->stop();
  if (report_out_.is_open()) report_out_.flush();
  source_->close();
}

// ---------------------------------------------------------------- capture thread

void Worker::noteSourceChange() {
  if (uplink_) uplink_->sendStatus(cameraStatus());
}

void Worker::captureLoop() {
  bool offline_logged = false;
  std::int64_t offline_since_us = 0;
  std::uint64_t window_frames = 0;
  std::int64_t window_start_us = monotonicUs();
  const auto interruptible_sleep = [&](double s) {
    std::unique_lock lock(stop_mutex_);
    stop_cv_.wait_for(lock, std::chrono::duration<double>(s), [&] { return stop_.load(); });
  };

  while (!stop_.load()) {
    const SourceState state = source_->state();
    if (state == SourceState::Ended) {
      spdlog::info("Source {} ended ({}); finishing the frames in flight", info_.uri,
                   source_->offlineReason());
      break;
    }
    if (state != SourceState::Online) {
      if (!offline_logged) {
        {
          std::lock_guard lock(status_mutex_);
          source_state_ = SourceState::Offline;
          source_reason_ = source_->offlineReason();
        }
        spdlog::warn("Camera source {} is offline: {}; retrying every {:.1f} s, tracking pauses",
                     info_.uri, source_->offlineReason(), options_.source_retry_s);
        offline_logged = true;
        offline_since_us = monotonicUs();
        measured_fps_.store(0);
        noteSourceChange();
      }
      interruptible_sleep(options_.source_retry_s);
      if (stop_.load()) break;
      if (source_->open() == 0) {
        spdlog::info("Camera source {} is back online after {:.1f} s", info_.uri,
                     (monotonicUs() - offline_since_us) * 1e-6);
        offline_logged = false;
        {
          std::lock_guard lock(status_mutex_);
          source_state_ = SourceState::Online;
          source_reason_.clear();
        }
        window_frames = 0;
        window_start_us = monotonicUs();
        noteSourceChange();
      } else {
        spdlog::debug("Camera source {} still offline: {}", info_.uri, source_->offlineReason());
        std::lock_guard lock(status_mutex_);
        source_reason_ = source_->offlineReason();
      }
      continue;
    }
    std::shared_ptr<Frame> frame = source_->grab(std::chrono::milliseconds(100));
    if (!frame) continue;
    frame->seq = frames_captured_.fetch_add(1);
    ++window_frames;
    const std::int64_t now = monotonicUs();
    if (now - window_start_us >= 1000000) {
      measured_fps_.store(window_frames * 1e6 / static_cast<double>(now - window_start_us));
      window_frames = 0;
      window_start_us = now;
    }
    const bool last = options_.max_frames > 0 &&
                      frame->seq + 1 >= static_cast<std::uint64_t>(options_.max_frames);
    std::shared_ptr<const Frame> shared = std::move(frame);
    if (full_frames_.load() && uplink_ && uplink_->ready()) full_slot_.put(shared);
    // A closed enrolment slot (enrolment over) refuses at once, whatever the source.
    if (enrolling_.load()) enrol_slot_.put(shared, !info_.live);
    if (!track_slot_.put(std::move(shared), !info_.live)) break;
    if (last) {
      spdlog::info("Captured {} frames (--max-frames); finishing", options_.max_frames);
      break;
    }
  }
  track_slot_.close();
  full_slot_.close();
  enrol_slot_.close();
  cpu_capture_s_.store(threadCpuSeconds());
}

v1::CameraStatus Worker::cameraStatus() const {
  v1::CameraStatus s;
  s.set_camera_id(options_.camera_id);
  {
    std::lock_guard lock(status_mutex_);
    const double fps = measured_fps_.load();
    if (source_state_ != SourceState::Online) {
      s.set_state(v1::SOURCE_STATE_OFFLINE);
      s.set_reason(source_reason_);
    } else if (info_.live && info_.fps > 0 && fps > 0 && fps < 0.5 * info_.fps) {
      s.set_state(v1::SOURCE_STATE_DEGRADED);
      s.set_reason("delivering " + std::to_string(static_cast<int>(fps + 0.5)) + " of " +
                   std::to_string(static_cast<int>(info_.fps + 0.5)) + " fps");
    } else {
      s.set_state(v1::SOURCE_STATE_ONLINE);
    }
  }
  s.set_frames_captured(frames_captured_.load());
  s.set_frames_dropped(track_slot_.dropped());
  s.set_fps(static_cast<float>(measured_fps_.load()));
  return s;
}

// ---------------------------------------------------------------- tracking thread

void Worker::rebuildTracker(const tracking::Tracker::Params& params,
                            std::vector<tracking::TargetModel> models, const std::string& origin) {
  if (tracker_ && sameParams(params, tracker_->params())) {
    const std::string error = tracker_->setModels(models);
    if (error.empty()) {
      spdlog::info("Tracker of {} now uses {} target models from {} ({}); samples kept",
                   options_.camera_id, models.size(), origin, viewsOf(models));
      return;
    }
    spdlog::error("Target models from {} rejected: {}; keeping the previous models", origin, error);
    return;
  }
  const std::string error = tracking::Tracker::validate(params, models);
  if (!error.empty()) {
    spdlog::error("Tracker setup from {} rejected: {}; {}", origin, error,
                  tracker_ ? "keeping the previous tracker" : "not tracking");
    return;
  }
  tracker_ = tracking::Tracker::create(params, std::move(models));
  tracker_->setGeometry(geometry_);
  spdlog::info("Tracking on {} with {} particles and {} target models from {} ({})",
               options_.camera_id, params.num_particles, tracker_->models().size(), origin,
               viewsOf(tracker_->models()));
}

void Worker::applyPending() {
  std::optional<v1::WorkerConfig> config;
  std::optional<v1::ReinitHint> hint;
  {
    std::lock_guard lock(pending_mutex_);
    config.swap(pending_config_);
    hint.swap(pending_hint_);
  }
  if (config) {
    if (config->thumbnail_width_px() > 0)
      thumbnail_width_px_ = static_cast<int>(config->thumbnail_width_px());
    if (config->thumbnail_fps() > 0) thumbnail_fps_ = config->thumbnail_fps();
    if (config->jpeg_quality() > 0) jpeg_quality_ = static_cast<int>(config->jpeg_quality());
    if (config->report_hypotheses() > 0)
      report_hypotheses_ = static_cast<int>(config->report_hypotheses());
    if (!config->calibration_yaml().empty()) {
      ConfigGeometry g = geometryFromConfig(*config, options_.camera_id,
                                            cv::Size(info_.width_px, info_.height_px), info_.uri);
      if (!g.warning.empty()) spdlog::warn("{}", g.warning);
      if (g.action == ConfigGeometry::Action::Clear) {
        geometry_.reset();
      } else if (g.action == ConfigGeometry::Action::Set) {
        const tracking::HeadGeometry hg = g.prior->geometry();
        const bool changed = !geometry_ || geometry_->geometry().head_height_m != hg.head_height_m;
        geometry_ = std::move(g.prior);
        if (changed)
          spdlog::info(
              "Geometry cue on {}: heads at {:.2f}-{:.2f} m, radius {:.2f}-{:.2f} m, floor "
              "x {:.1f}..{:.1f} y {:.1f}..{:.1f} m",
              options_.camera_id, hg.head_height_m[0], hg.head_height_m[1], hg.head_radius_m[0],
              hg.head_radius_m[1], hg.floor_area_m[0], hg.floor_area_m[2], hg.floor_area_m[1],
              hg.floor_area_m[3]);
      }
      if (tracker_) tracker_->setGeometry(geometry_);
    }
    tracking::Tracker::Params params = options_.tracker_params;
    std::vector<tracking::TargetModel> models;
    std::string error;
    if (!trackerSetupFromConfig(*config, params, models, error)) {
      spdlog::error("WorkerConfig models unusable: {}", error);  // checked on receipt; defensive
    } else {
      if (config->has_tracker()) active_params_ = params;
      if (!models.empty()) {
        editor_models_ = true;
        if (enrolling_.exchange(false)) {
          spdlog::info("Automatic enrolment on {} ends: the editor's target models replace it",
                       options_.camera_id);
          enrol_slot_.close();
        }
        rebuildTracker(active_params_, std::move(models), "the editor");
      } else if (!options_.local_models.empty() && config->has_tracker()) {
        rebuildTracker(params, options_.local_models, "--model (editor parameters)");
      } else if (!enrolled_models_.empty()) {
        editor_models_ = false;
        rebuildTracker(active_params_, enrolled_models_, "automatic enrolment (editor parameters)");
      } else if (!tracker_) {
        spdlog::info(enrolling_.load()
                         ? "Editor sent no target models; enrolling automatically"
                         : "Editor sent no target models; waiting for them before tracking");
      }
      if (enrolling_.load()) {
        std::lock_guard lock(enrol_mutex_);
        enrol_restart_ = active_params_;  // the enrolment thread restarts on a new layout
      }
    }
  }
  if (hint && tracker_) {
    const auto& h = *hint;
    const cv::Size2d axes(h.hx_px(), h.hy_px());
    if (hintOutsideImage(h)) return;
    bool ok = false;
    if (h.kind() == v1::ReinitHint::KIND_LINE) {
      ok = tracker_->hintLine(h.line_a(), h.line_b(), h.line_c(), h.line_sigma_px(), h.fraction(),
                              axes);
    } else {
      ok = tracker_->hintPoint(cv::Point2d(h.x_px(), h.y_px()),
                               cv::Matx22d(h.cov_xx(), h.cov_xy(), h.cov_xy(), h.cov_yy()),
                               h.fraction(), axes);
    }
    if (ok) {
      ++hints_applied_;
    } else {
      spdlog::debug("Tracker refused a reinit hint for {}", options_.camera_id);
    }
  }
}

// A well-formed hint that cannot reach this camera's image (a line that misses it, a point
// further outside than its spread and the head's size: a wrong calibration, or a hint meant
// for another camera) is refused here, logged (the first, then every hundredth) and counted;
// the tracker would ignore it too.
bool Worker::hintOutsideImage(const v1::ReinitHint& h) {
  const cv::Size2d axes(h.hx_px(), h.hy_px());
  std::optional<tracking::ReinitHint> checked =
      h.kind() == v1::ReinitHint::KIND_LINE
          ? tracking::ReinitHint::line(h.line_a(), h.line_b(), h.line_c(), h.line_sigma_px(),
                                       h.fraction(), axes)
          : tracking::ReinitHint::point(cv::Point2d(h.x_px(), h.y_px()),
                                        cv::Matx22d(h.cov_xx(), h.cov_xy(), h.cov_xy(), h.cov_yy()),
                                        h.fraction(), axes);
  const cv::Size size(info_.width_px, info_.height_px);
  if (!checked || size.width <= 0 || size.height <= 0 || checked->clipTo(size)) return false;
  const std::uint64_t n = ++hints_outside_image_;
  if (n % 100 == 1) {
    const std::string where =
        h.kind() == v1::ReinitHint::KIND_LINE
            ? fmt::format("line {:.3g}x + {:.3g}y + {:.3g} = 0", h.line_a(), h.line_b(), h.line_c())
            : fmt::format("point ({:.0f}, {:.0f})", h.x_px(), h.y_px());
    spdlog::warn("Reinit hint for {} ({}) lies outside its {}x{} image; ignored ({} so far)",
                 options_.camera_id, where, size.width, size.height, n);
  }
  return true;
}

void Worker::trackingLoop() {
  for (;;) {
    std::shared_ptr<const Frame> frame = track_slot_.take(std::chrono::milliseconds(100));
    applyPending();
    applyEnrolled();
    if (!frame) {
      if (track_slot_.closed()) break;
      continue;
    }
    processFrame(frame);
  }
  end_mono_us_.store(monotonicUs());
  end_cpu_s_.store(processCpuSeconds());
  cpu_tracking_s_.store(threadCpuSeconds());
  {
    std::lock_guard lock(wait_mutex_);
    finished_.store(true);
  }
  wait_cv_.notify_all();
}

void Worker::processFrame(const std::shared_ptr<const Frame>& shared) {
  const Frame& frame = *shared;
  v1::Envelope env;
  v1::TrackReport* r = env.mutable_track_report();
  const bool active = tracker_ != nullptr;
  if (active) {
    // The frame's time (the evidence timeout and the background model run on it): media time
    // for a file read as fast as it is consumed, the capture clock otherwise.
    const double t_s = info_.live
                           ? frame.capture_mono_us * 1e-6
                           : static_cast<double>(frame.seq) / (info_.fps > 0 ? info_.fps : 30.0);
    {
      std::optional<tracking::PersonDetections> done;
      {
        std::lock_guard lock(detect_mutex_);
        done.swap(detect_done_);
      }
      if (done) tracker_->setDetections(std::move(*done));
    }
    // The update's CPU time beside its wall time (result.update_ms): on a loaded host the wall
    // time's tail is other processes' (preemption), the CPU time is the tracker's own.
    const double cpu0_s = threadCpuSeconds();
    const tracking::TrackResult result = tracker_->update(frame.bgr(), t_s);
    update_cpu_us_.add(static_cast<std::int64_t>(std::lround((threadCpuSeconds() - cpu0_s) * 1e6)));
    postDetection(shared, result, t_s);
    tracking::fillReport(result, *r);
    while (r->hypotheses_size() > report_hypotheses_) r->mutable_hypotheses()->RemoveLast();
    update_ms_x1000_.add(static_cast<std::int64_t>(std::lround(result.update_ms * 1000.0)));
    if (!warned_threshold_ && result.frame_ok && result.threshold >= 1.0) {
      // rho is at most 1: the background grid held much of the target.
      warned_threshold_ = true;
      spdlog::warn(
          "Appearance threshold {:.2f} on {}: no sample can reach it, the target will "
          "not be found; the person fills much of the frame (give --start-ellipse)",
          result.threshold, options_.camera_id);
    }
  } else {
    r->set_status(v1::TRACK_STATUS_UNSPECIFIED);
  }
  r->set_camera_id(options_.camera_id);
  r->set_seq(frame.seq);
  r->set_frames_dropped(track_slot_.dropped());
  r->set_width_px(static_cast<std::uint32_t>(frame.width()));
  r->set_height_px(static_cast<std::uint32_t>(frame.height()));
  const std::optional<std::int64_t> offset = uplink_ ? uplink_->editorOffsetUs() : std::nullopt;
  const std::int64_t editor_us = frame.capture_wall_us + offset.value_or(0);
  r->set_capture_time_us(editor_us);

  if (active) answerModelSamples(frame);
  if (uplink_ && uplink_->ready()) {
    if (uplink_->sendReport(env)) latency_sent_.add(monotonicUs() - frame.capture_mono_us);
    // Both are cut and encoded here, not on the encoder thread: a head crop costs the tracking
    // thread less than the measurement's noise (README: roomcast-eval worker --head-crops).
    if (thumbnail_fps_ > 0 && thumbnail_pacer_.due(frame.capture_mono_us, thumbnail_fps_))
      sendThumbnail(frame, editor_us);
    if (head_crops_.load() && r->status() == v1::TRACK_STATUS_TRACKING &&
        head_crop_pacer_.due(frame.capture_mono_us, head_crop_fps_.load()))
      sendHeadCrop(frame, *r, editor_us);
  }
  if (report_out_.is_open()) {
    report_out_ << reportJson(*r, frame.capture_wall_us,
                              offset ? std::optional<std::int64_t>(editor_us) : std::nullopt,
                              active)
                << '\n';
    latency_written_.add(monotonicUs() - frame.capture_mono_us);
  }
  ++frames_processed_;
}

// ---------------------------------------------------------------- detector thread

// Hands this frame and the tracker's heads to the detector thread when it is due (at
// detector_rate_hz on the frames' own clock) and the detector is idle; never waits.
void Worker::postDetection(const std::shared_ptr<const Frame>& frame,
                           const tracking::TrackResult& result, double time_s) {
  const tracking::Tracker::Params& p = tracker_->params();
  if (!(p.detector_rate_hz > 0) || !result.frame_ok) return;
  const auto t_us = static_cast<std::int64_t>(std::llround(time_s * 1e6));
  if (!detect_pacer_.due(t_us, p.detector_rate_hz)) return;
  {
    std::lock_guard lock(detect_mutex_);
    if (detect_busy_) {
      ++detector_skipped_busy_;
      return;
    }
    detect_busy_ = true;
    detect_job_ = DetectJob{frame, tracking::detectorHeads(result), time_s, p};
  }
  detect_cv_.notify_all();
}

void Worker::detectorLoop() {
  std::unique_ptr<tracking::PersonDetector> detector;
  tracking::Tracker::Params params;
  for (;;) {
    DetectJob job;
    {
      std::unique_lock lock(detect_mutex_);
      detect_cv_.wait(lock, [&] { return stop_.load() || detect_job_.has_value(); });
      if (stop_.load()) break;
      job = std::move(*detect_job_);
      detect_job_.reset();
    }
    if (!detector || !(job.params == params)) {
      if (!detector)
        spdlog::info(
            "Person detector on {}: HOG around the tracked heads at {:.1f} Hz{}, evidence held "
            "{:.1f} s",
            options_.camera_id, job.params.detector_rate_hz,
            job.params.detector_width_px > 0
                ? fmt::format(" and the whole frame at {} px wide", job.params.detector_width_px)
                : std::string(),
            job.params.detector_hold_s);
      params = job.params;
      detector = std::make_unique<tracking::PersonDetector>(params);
    }
    tracking::PersonDetections d = detector->detect(job.frame->bgr(), job.heads, job.time_s);
    job.frame.reset();  // the frame goes back to the source now, not with the next job
    ++detector_runs_;
    detector_found_ += d.found.size();
    detect_ms_x1000_.add(static_cast<std::int64_t>(std::lround(d.detect_ms * 1000.0)));
    std::lock_guard lock(detect_mutex_);
    detect_done_ = std::move(d);
    detect_busy_ = false;
  }
  cpu_detector_s_.store(threadCpuSeconds());
}

void Worker::answerModelSamples(const Frame& frame) {
  std::vector<v1::ModelSample> samples;
  {
    std::lock_guard lock(pending_mutex_);
    samples.swap(pending_samples_);
  }
  for (const auto& s : samples) {
    v1::Envelope env;
    v1::ModelSampleResult* r = env.mutable_model_sample_result();
    *r = takeModelSample(s, frame.bgr(), frame.seq, *tracker_);
    r->set_camera_id(options_.camera_id);
    if (!r->refused().empty())
      spdlog::debug("Model sample {} of {} refused: {}", s.id(), options_.camera_id, r->refused());
    if (uplink_ && uplink_->sendSampleResult(env)) ++model_samples_answered_;
  }
}

// ---------------------------------------------------------------- enrolment thread

void Worker::applyEnrolled() {
  std::optional<std::vector<tracking::TargetModel>> models;
  std::optional<tracking::Ellipse> head;
  {
    std::lock_guard lock(enrol_mutex_);
    models.swap(enrolled_pending_);
    head.swap(enrolled_head_);
  }
  if (!models) return;
  enrolled_models_ = std::move(*models);
  if (editor_models_) return;
  const bool fresh = tracker_ == nullptr;
  rebuildTracker(active_params_, enrolled_models_, "automatic enrolment");
  // A new tracker starts where the face was, and measures the background away from it
  // (measured over the whole frame, the face itself would raise the appearance threshold).
  if (fresh && tracker_ && head) tracker_->initAround({*head}, 0.15 * head->hx);
}

void Worker::enrolmentLoop() {
  std::size_t views_seen = 0;
  std::int64_t front_us = 0;  // capture time (monotonic) of the front model
  std::string why = "the source ended";
  while (enrolling_.load()) {
    std::shared_ptr<const Frame> frame = enrol_slot_.take(std::chrono::milliseconds(100));
    {
      std::lock_guard lock(enrol_mutex_);
      if (enrol_restart_) {
        if (!(enrol_restart_->layout == enroller_->trackerParams().layout)) {
          // Models enrolled so far have the old bin layout: start over with the new one.
          spdlog::info("Automatic enrolment on {} restarts: the editor's histogram layout is {}",
                       options_.camera_id, enrol_restart_->layout.describe());
          enroller_ = std::make_unique<tracking::AutoEnroller>(tracking::AutoEnrolParams{},
                                                               *enrol_restart_);
          views_seen = 0;
          front_us = 0;
        }
        enrol_restart_.reset();
      }
    }
    if (!frame) {
      if (enrol_slot_.closed()) break;
      continue;
    }
    // Media time for a file read as fast as it is consumed, the capture clock otherwise.
    const double t_s = info_.live
                           ? frame->capture_mono_us * 1e-6
                           : static_cast<double>(frame->seq) / (info_.fps > 0 ? info_.fps : 30.0);
    if (!enroller_->feed(frame->bgr(), t_s)) continue;
    ++enrolment_frames_;
    const auto& views = enroller_->views();
    if (views.size() > views_seen) {
      for (; views_seen < views.size(); ++views_seen) {
        const auto& v = views[views_seen];
        spdlog::info(
            "Enrolled view {} on {} at frame {} (ellipse {:.0f},{:.0f} {:.0f}x{:.0f}, front rho "
            "{:.3f} of {:.3f})",
            v.view, options_.camera_id, frame->seq, v.ellipse.x, v.ellipse.y, v.ellipse.hx,
            v.ellipse.hy, v.front_rho, enroller_->frontLevel());
      }
      ++views_enrolled_;
      if (front_us == 0) front_us = frame->capture_mono_us;
      const auto& models = enroller_->models();
      try {
        tracking::saveModelFile(options_.auto_enrol_file, models);
        spdlog::info("Wrote {} target models ({}) to {}", models.size(), viewsOf(models),
                     options_.auto_enrol_file);
      } catch (const std::exception& e) {
        spdlog::error("Automatic enrolment: {}; the models are used but not saved", e.what());
      }
      {
        std::lock_guard lock(enrol_mutex_);
        enrolled_pending_ = models;
        enrolled_head_ = views.back().ellipse;
      }
      if (models.size() >= 3) {
        why = "front, side and back captured";
        break;
      }
    } else if (front_us != 0 &&
               frame->capture_mono_us - front_us > options_.auto_enrol_views_s * 1e6) {
      why = "no further view within " +
            std::to_string(static_cast<int>(options_.auto_enrol_views_s)) + " s of the front (" +
            viewsOf(enroller_->models()) + ")";
      break;
    }
  }
  if (enrolling_.exchange(false))
    spdlog::info("Automatic enrolment on {} ends: {}", options_.camera_id, why);
  enrol_slot_.close();
  cpu_enrolment_s_.store(threadCpuSeconds());
}

void Worker::sendThumbnail(const Frame& frame, std::int64_t editor_capture_us) {
  const cv::Mat& bgr = frame.bgr();
  if (bgr.empty()) return;
  const cv::Mat small = resizeToWidth(bgr, thumbnail_width_px_);
  v1::Envelope env;
  v1::Frame* f = env.mutable_frame();
  f->set_jpeg(encodeJpeg(small, jpeg_quality_));
  if (f->jpeg().empty()) return;
  ++thumbnails_encoded_;
  f->set_camera_id(options_.camera_id);
  f->set_seq(frame.seq);
  f->set_capture_time_us(editor_capture_us);
  f->set_kind(v1::FRAME_KIND_THUMBNAIL);
  f->set_width_px(static_cast<std::uint32_t>(small.cols));
  f->set_height_px(static_cast<std::uint32_t>(small.rows));
  uplink_->sendFrame(env);
}

void Worker::sendHeadCrop(const Frame& frame, const v1::TrackReport& report,
                          std::int64_t editor_capture_us) {
  const cv::Mat& bgr = frame.bgr();
  if (bgr.empty()) return;
  const auto& e = report.estimate();
  const double side = head_crop_scale_.load() * 2.0 * std::max(e.hx_px(), e.hy_px());
  if (!std::isfinite(side) || side < 8 || !std::isfinite(e.x_px()) || !std::isfinite(e.y_px()))
    return;
  const cv::Rect want(static_cast<int>(std::lround(e.x_px() - side / 2)),
                      static_cast<int>(std::lround(e.y_px() - side / 2)),
                      static_cast<int>(std::lround(side)), static_cast<int>(std::lround(side)));
  const cv::Rect crop = want & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (crop.width < 8 || crop.height < 8) return;
  v1::Envelope env;
  v1::Frame* f = env.mutable_frame();
  const int q = full_quality_.load();
  f->set_jpeg(encodeJpeg(bgr(crop), q > 0 ? q : jpeg_quality_));
  if (f->jpeg().empty()) return;
  ++head_crops_encoded_;
  f->set_camera_id(options_.camera_id);
  f->set_seq(frame.seq);
  f->set_capture_time_us(editor_capture_us);
  f->set_kind(v1::FRAME_KIND_HEAD_CROP);
  f->set_width_px(static_cast<std::uint32_t>(crop.width));
  f->set_height_px(static_cast<std::uint32_t>(crop.height));
  f->set_offset_x_px(static_cast<std::uint32_t>(crop.x));
  f->set_offset_y_px(static_cast<std::uint32_t>(crop.y));
  f->set_full_width_px(static_cast<std::uint32_t>(bgr.cols));
  f->set_full_height_px(static_cast<std::uint32_t>(bgr.rows));
  uplink_->sendFrame(env);
}

// ---------------------------------------------------------------- encoder thread

void Worker::encoderLoop() {
  RatePacer pacer;
  for (;;) {
    std::shared_ptr<const Frame> frame = full_slot_.take(std::chrono::milliseconds(100));
    if (!frame) {
      if (full_slot_.closed()) break;
      continue;
    }
    if (!full_frames_.load() || !uplink_->ready()) continue;
    if (!pacer.due(frame->capture_mono_us, full_max_fps_.load())) continue;
    v1::Envelope env;
    v1::Frame* f = env.mutable_frame();
    if (frame->format() == PixelFormat::Mjpeg) {
      f->set_jpeg(std::string(frame->jpegBytes()));  // the camera's own bytes
    } else {
      const int q = full_quality_.load();
      f->set_jpeg(encodeJpeg(frame->bgr(), q > 0 ? q : jpeg_quality_));
      if (f->jpeg().empty()) continue;
    }
    ++full_frames_encoded_;
    const auto offset = uplink_->editorOffsetUs();
    f->set_camera_id(options_.camera_id);
    f->set_seq(frame->seq);
    f->set_capture_time_us(frame->capture_wall_us + offset.value_or(0));
    f->set_kind(v1::FRAME_KIND_FULL);
    f->set_width_px(static_cast<std::uint32_t>(frame->width()));
    f->set_height_px(static_cast<std::uint32_t>(frame->height()));
    uplink_->sendFrame(env);
  }
  cpu_encoder_s_.store(threadCpuSeconds());
}

// ---------------------------------------------------------------- summary

std::string Worker::summaryJson() const {
  using nlohmann::json;
  const std::int64_t end_us = end_mono_us_.load() ? end_mono_us_.load() : monotonicUs();
  const double wall_s = std::max(1e-6, (end_us - start_mono_us_) * 1e-6);
  const double cpu_s =
      (end_mono_us_.load() ? end_cpu_s_.load() : processCpuSeconds()) - start_cpu_s_;
  auto lat = [](const LatencyStats& l) {
    return json{{"count", l.count()},
                {"p50_us", l.percentileUs(50)},
                {"p99_us", l.percentileUs(99)},
                {"mean_us", l.meanUs()}};
  };
  json j;
  j["camera_id"] = options_.camera_id;
  j["source"] = info_.uri;
  j["width_px"] = info_.width_px;
  j["height_px"] = info_.height_px;
  j["nominal_fps"] = info_.fps;
  j["editor"] = uplink_ != nullptr;
  j["wall_s"] = wall_s;
  j["frames_captured"] = frames_captured_.load();
  j["frames_processed"] = frames_processed_.load();
  j["frames_dropped"] = track_slot_.dropped();
  j["fps_processed"] = frames_processed_.load() / wall_s;
  j["thumbnails_encoded"] = thumbnails_encoded_.load();
  j["full_frames_encoded"] = full_frames_encoded_.load();
  j["head_crops_encoded"] = head_crops_encoded_.load();
  j["hints_applied"] = hints_applied_.load();
  j["hints_outside_image"] = hints_outside_image_.load();
  j["model_samples_answered"] = model_samples_answered_.load();
  if (!options_.auto_enrol_file.empty()) {
    j["enrolment"] = {{"frames", enrolment_frames_.load()}, {"updates", views_enrolled_.load()}};
  }
  j["cpu"] = {{"process_s", cpu_s},
              {"process_percent_of_one_core", 100.0 * cpu_s / wall_s},
              {"capture_thread_s", cpu_capture_s_.load()},
              {"tracking_thread_s", cpu_tracking_s_.load()},
              {"encoder_thread_s", cpu_encoder_s_.load()},
              {"enrolment_thread_s", cpu_enrolment_s_.load()},
              {"detector_thread_s", cpu_detector_s_.load()},
              {"network_thread_s", uplink_ ? uplink_->ioThreadCpuSeconds() : 0.0}};
  j["latency_capture_to_report_sent"] = lat(latency_sent_);
  j["latency_capture_to_report_written"] = lat(latency_written_);
  j["tracker_update_ms"] = {{"p50", update_ms_x1000_.percentileUs(50) / 1000.0},
                            {"p99", update_ms_x1000_.percentileUs(99) / 1000.0},
                            {"cpu_p50", update_cpu_us_.percentileUs(50) / 1000.0},
                            {"cpu_p99", update_cpu_us_.percentileUs(99) / 1000.0}};
  j["person_detector"] = {{"runs", detector_runs_.load()},
                          {"people_found", detector_found_.load()},
                          {"skipped_busy", detector_skipped_busy_.load()},
                          {"ms_p50", detect_ms_x1000_.percentileUs(50) / 1000.0},
                          {"ms_p99", detect_ms_x1000_.percentileUs(99) / 1000.0}};
  if (uplink_) {
    const auto s = uplink_->stats();
    j["uplink"] = {{"connect_attempts", s.connect_attempts},
                   {"sessions", s.sessions},
                   {"protocol_errors", s.protocol_errors},
                   {"reports_sent", s.reports_sent},
                   {"reports_not_sent", s.not_sent},
                   {"thumbnails_sent", s.thumbnails_sent},
                   {"full_frames_sent", s.full_frames_sent},
                   {"clock_offset_us", s.clock_offset_us},
                   {"clock_rtt_us", s.clock_rtt_us},
                   {"dropped_for_slow_editor", s.connection.dropped_out}};
  }
  return j.dump(2);
}

}  // namespace roomcast::worker

#include "roomcast/worker/worker_protocol.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/framing.hpp"
#include "roomcast/tracking/model_io.hpp"

namespace roomcast::worker {

namespace {

bool finite(double v) {
  return std::isfinite(v);
}

// Wire values are floats; print them with the digits they carry, not a float's binary tail.
double digits(float v, double scale) {
  return std::isfinite(v) ? std::round(v * scale) / scale : 0.0;
}
double px(float v) {
  return digits(v, 100.0);
}
double unit(float v) {
  return digits(v, 10000.0);
}

}  // namespace

std::string checkWorkerConfig(const v1::WorkerConfig& c, const std::string& camera_id) {
  if (!c.camera_id().empty() && c.camera_id() != camera_id) {
    return "WorkerConfig is for camera '" + c.camera_id() + "', this worker is '" + camera_id + "'";
  }
  if (!finite(c.thumbnail_fps()) || c.thumbnail_fps() < 0 || c.thumbnail_fps() > 120) {
    return "WorkerConfig.thumbnail_fps " + std::to_string(c.thumbnail_fps()) +
           " is outside [0, 120]";
  }
  if (c.thumbnail_width_px() > 8192) return "WorkerConfig.thumbnail_width_px is over 8192";
  if (c.jpeg_quality() > 100) return "WorkerConfig.jpeg_quality is over 100";
  if (c.report_hypotheses() > 1000) return "WorkerConfig.report_hypotheses is over 1000";
  if (!c.calibration_yaml().empty()) {
    try {
      parseCamera(c.calibration_yaml(), camera_id, "WorkerConfig.calibration_yaml");
    } catch (const std::exception& e) {
      return std::string("WorkerConfig calibration does not parse: ") + e.what();
    }
  }
  if (c.has_geometry()) {
    const auto& g = c.geometry();
    for (float v : {g.head_height_min_m(), g.head_height_max_m(), g.head_radius_min_m(),
                    g.head_radius_max_m(), g.floor_x_min_m(), g.floor_y_min_m(), g.floor_x_max_m(),
                    g.floor_y_max_m()})
      if (!finite(v)) return "WorkerConfig.geometry has a NaN or infinite value";
    if (!(g.head_height_min_m() < g.head_height_max_m()) || g.head_height_min_m() < 0 ||
        g.head_height_max_m() > 5)
      return "WorkerConfig.geometry head height range is not a range within [0, 5] m";
    if (!(g.head_radius_min_m() < g.head_radius_max_m()) || g.head_radius_min_m() <= 0 ||
        g.head_radius_max_m() > 1)
      return "WorkerConfig.geometry head radius range is not a range within (0, 1] m";
  }
  const auto& t = c.tracker();
  for (float v : {t.weight_sigma(), t.noise_position_px(), t.noise_velocity_px(), t.noise_axes_px(),
                  t.noise_scale_rate(), t.kickoff_fraction(), t.appearance_k_sigma(),
                  t.adapt_alpha(), t.adapt_min_rho(), t.similarity_smoothing()}) {
    if (!finite(v)) return "WorkerConfig.tracker has a NaN or infinite value";
  }
  if (c.models_size() == 0) return "";  // models may come later (or from --model)
  tracking::Tracker::Params params;
  std::vector<tracking::TargetModel> models;
  std::string error;
  if (!trackerSetupFromConfig(c, params, models, error)) return error;
  return tracking::Tracker::validate(params, models);
}

bool trackerSetupFromConfig(const v1::WorkerConfig& config, tracking::Tracker::Params& params,
                            std::vector<tracking::TargetModel>& models, std::string& error) {
  params = tracking::paramsFromProto(config.tracker());
  models.clear();
  for (const auto& m : config.models()) {
    tracking::TargetModel model;
    if (!tracking::fromProto(m, model, &error)) return false;
    models.push_back(std::move(model));
  }
  return true;
}

ConfigGeometry geometryFromConfig(const v1::WorkerConfig& config, const std::string& camera_id,
                                  cv::Size frame_size, const std::string& source_uri) {
  ConfigGeometry out;
  if (config.calibration_yaml().empty()) return out;
  CameraModel cam;
  try {
    cam = parseCamera(config.calibration_yaml(), camera_id, "WorkerConfig");
  } catch (const std::exception&) {
    return out;  // checkWorkerConfig refused it on receipt
  }
  // The editor fits the calibration to the size in our hello (common's rule: a centred crop
  // within 2 % per axis); a size that still differs is an editor that did not.
  const CalibrationFit fit = fitCalibrationToFrame(cam, frame_size, "WorkerConfig", source_uri);
  if (!fit.ok || fit.adjusted)
    out.warning = fit.message + (fit.ok ? ""
                                        : ": the editor's epipolar geometry will not fit this "
                                          "camera; no geometry cue");
  if (!fit.ok) {
    out.action = ConfigGeometry::Action::Clear;
    return out;
  }
  if (!config.has_geometry()) return out;
  const auto& g = config.geometry();
  tracking::HeadGeometry hg;
  hg.head_height_m = {g.head_height_min_m(), g.head_height_max_m()};
  hg.head_radius_m = {g.head_radius_min_m(), g.head_radius_max_m()};
  if (g.floor_x_min_m() < g.floor_x_max_m() && g.floor_y_min_m() < g.floor_y_max_m())
    hg.floor_area_m = {g.floor_x_min_m(), g.floor_y_min_m(), g.floor_x_max_m(), g.floor_y_max_m()};
  out.action = ConfigGeometry::Action::Set;
  out.prior.emplace(fit.camera, hg);
  return out;
}

std::string checkModelSample(const v1::ModelSample& s) {
  for (double v : {double{s.x_px()}, double{s.y_px()}, double{s.hx_px()}, double{s.hy_px()},
                   double{s.vx_px()}, double{s.vy_px()}})
    if (!finite(v)) return "ModelSample has a NaN or infinite value";
  if (s.hx_px() < 1 || s.hy_px() < 1) return "ModelSample half axes are below 1 px";
  if (std::abs(s.vx_px()) > 1000 || std::abs(s.vy_px()) > 1000)
    return "ModelSample motion is above 1000 px per frame";
  if (s.view().empty() || s.view().size() > 32)
    return "ModelSample.view must have 1 to 32 characters";
  return "";
}

v1::ModelSampleResult takeModelSample(const v1::ModelSample& sample, const cv::Mat& bgr,
                                      std::uint64_t frame_seq, const tracking::Tracker& tracker) {
  constexpr std::uint64_t kMaxFramesLate = 3;
  v1::ModelSampleResult r;
  r.set_camera_id(sample.camera_id());
  r.set_id(sample.id());
  r.set_seq(frame_seq);
  r.set_person_evidence(-1);
  if (frame_seq < sample.seq() || frame_seq - sample.seq() > kMaxFramesLate) {
    r.set_refused(fmt::format("frame {} is not within {} frames after the sample's frame {}",
                              frame_seq, kMaxFramesLate, sample.seq()));
    return r;
  }
  const double k = static_cast<double>(frame_seq - sample.seq());
  const tracking::Ellipse e{sample.x_px() + k * sample.vx_px(), sample.y_px() + k * sample.vy_px(),
                            sample.hx_px(), sample.hy_px()};
  if (bgr.empty() || e.x - e.hx < 0 || e.y - e.hy < 0 || e.x + e.hx > bgr.cols - 1 ||
      e.y + e.hy > bgr.rows - 1) {
    r.set_refused(
        fmt::format("the head ({:.0f},{:.0f} {:.0f}x{:.0f}) is not wholly inside the "
                    "{}x{} frame {}",
                    e.x, e.y, e.hx, e.hy, bgr.cols, bgr.rows, frame_seq));
    return r;
  }
  tracking::TargetModel m;
  if (!tracking::makeTargetModel(sample.view(), bgr, e, tracker.params().layout, m)) {
    r.set_refused(fmt::format("no histogram at {:.0f},{:.0f} in frame {}", e.x, e.y, frame_seq));
    return r;
  }
  *r.mutable_model() = tracking::toProto(m);
  r.set_person_evidence(static_cast<float>(tracker.personEvidenceAt(e)));
  return r;
}

std::string checkReinitHint(const v1::ReinitHint& h) {
  if (!finite(h.fraction()) || h.fraction() <= 0 || h.fraction() > 1) {
    return "ReinitHint.fraction " + std::to_string(h.fraction()) + " is outside (0, 1]";
  }
  if (!finite(h.hx_px()) || !finite(h.hy_px()) || h.hx_px() < 0 || h.hy_px() < 0) {
    return "ReinitHint half axes are negative or not finite";
  }
  switch (h.kind()) {
    case v1::ReinitHint::KIND_LINE: {
      if (!finite(h.line_a()) || !finite(h.line_b()) || !finite(h.line_c()) ||
          !finite(h.line_sigma_px())) {
        return "ReinitHint line has a NaN or infinite coefficient";
      }
      if (std::hypot(h.line_a(), h.line_b()) < 1e-9)
        return "ReinitHint line is degenerate (a = b = 0)";
      if (h.line_sigma_px() < 0) return "ReinitHint.line_sigma_px is negative";
      return "";
    }
    case v1::ReinitHint::KIND_POINT: {
      for (double v : {static_cast<double>(h.x_px()), static_cast<double>(h.y_px()),
                       static_cast<double>(h.cov_xx()), static_cast<double>(h.cov_xy()),
                       static_cast<double>(h.cov_yy())}) {
        if (!finite(v)) return "ReinitHint point has a NaN or infinite value";
      }
      const double det = static_cast<double>(h.cov_xx()) * h.cov_yy() -
                         static_cast<double>(h.cov_xy()) * h.cov_xy();
      if (h.cov_xx() < 0 || h.cov_yy() < 0 || det < -1e-6) {
        return "ReinitHint covariance is not positive semi-definite";
      }
      return "";
    }
    default:
      return "ReinitHint.kind is unspecified";
  }
}

std::string checkStreamControl(const v1::StreamControl& c) {
  if (!finite(c.max_fps()) || c.max_fps() < 0)
    return "StreamControl.max_fps is negative or not finite";
  if (c.jpeg_quality() > 100) return "StreamControl.jpeg_quality is over 100";
  if (!finite(c.head_crop_fps()) || c.head_crop_fps() < 0 || c.head_crop_fps() > 240)
    return "StreamControl.head_crop_fps is not in [0, 240]";
  if (!finite(c.head_crop_scale()) || c.head_crop_scale() < 0 || c.head_crop_scale() > 8)
    return "StreamControl.head_crop_scale is not in [0, 8]";
  return "";
}

const char* statusName(v1::TrackStatus status, bool tracking_active) {
  if (!tracking_active) return "idle";  // no target models yet
  return trackStatusName(status);
}

std::string reportJson(const v1::TrackReport& r, std::int64_t local_capture_us,
                       std::optional<std::int64_t> editor_time_us, bool tracking_active) {
  nlohmann::json j;
  j["seq"] = r.seq();
  j["capture_time_us"] = local_capture_us;
  if (editor_time_us) j["editor_time_us"] = *editor_time_us;
  j["status"] = statusName(r.status(), tracking_active);
  const auto& e = r.estimate();
  j["x"] = px(e.x_px());
  j["y"] = px(e.y_px());
  j["hx"] = px(e.hx_px());
  j["hy"] = px(e.hy_px());
  j["vx"] = px(e.vx_px());
  j["vy"] = px(e.vy_px());
  nlohmann::json rho = nlohmann::json::object(), smoothed = nlohmann::json::object();
  for (const auto& s : r.scores()) {
    rho[s.view()] = unit(s.rho());
    smoothed[s.view()] = unit(s.rho_smoothed());
  }
  j["rho"] = rho;
  j["rho_smoothed"] = smoothed;
  j["best_view"] = r.best_view();
  j["threshold"] = unit(r.appearance_threshold());
  j["found_fraction"] = unit(r.found_fraction());
  j["update_ms"] = digits(r.processing_ms(), 1000.0);
  j["hint_applied"] = r.hint_applied();
  if (r.geometry_distance_m() >= 0)
    j["geometry_distance_m"] = digits(r.geometry_distance_m(), 100.0);
  j["frames_dropped"] = r.frames_dropped();
  j["width"] = r.width_px();
  j["height"] = r.height_px();
  nlohmann::json hyps = nlohmann::json::array();
  for (const auto& h : r.hypotheses()) {
    hyps.push_back({{"x", px(h.x_px())},
                    {"y", px(h.y_px())},
                    {"hx", px(h.hx_px())},
                    {"hy", px(h.hy_px())},
                    {"weight", unit(h.weight())},
                    {"rho", unit(h.rho())}});
  }
  j["hypotheses"] = hyps;
  return j.dump();
}

}  // namespace roomcast::worker

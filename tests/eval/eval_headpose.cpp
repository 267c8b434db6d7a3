// roomcast-eval headpose: 3-D head pose (server/headpose) on the synthetic classroom against
// its ground truth, for a camera pair (default cam2,cam3) and one or more seeds. Per seed:
// the model is acquired automatically (face detector, eye/mouth cues, stereo) at the first
// frame where that succeeds, or from the ground-truth image points with --manual; then
// every frame is tracked. Reports the median position error (m, head centre), yaw, pitch and
// 3-D forward-direction errors (deg) over the frames with a reliable pose, the fraction of
// frames with a reliable pose among those where two cameras (both of a pair) see the face
// from the front or side (face angle < 75 deg and not hidden) -- the frames before the model
// is acquired included, as frames without a pose (tracked_fraction_after_model leaves them
// out) --, losses, recoveries, ms per frame for the pair (tracking only, rendering excluded;
// one thread), and how often the camera the estimated
// face looks at most directly is the ground truth's most frontal camera.
// With --pair-auto the pair is the running editor's (editor::chooseHeadPosePair on the colour
// trackers' front rho, frame by frame; a change means a new tracker and model) and the frames
// counted are those where two of the room's cameras see the face, whichever pair is chosen.
// With --director, also the colour trackers of every room camera (enrolled per camera from
// ground truth, as roomcast-eval track does) feed two offline directors frame by frame: the
// seed's rho-only rule and the pose-aware score rho + w cos(face angle) (w from
// --face-angle-weight); both report on_most_frontal (fraction of frames after the first 2 s
// where the on-air camera is the ground truth's most frontal one) and their cuts.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval_enrolment.hpp"
#include "eval_headpose_support.hpp"
#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/face_detector.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/editor/director.hpp"
#include "roomcast/editor/head_pose_service.hpp"
#include "roomcast/headpose/acquisition.hpp"
#include "roomcast/headpose/head_tracker.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace {

using roomcast::eval::percentile;

using nlohmann::json;
using namespace roomcast::headpose;
using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;

struct Options {
  std::string scene = "config/classroom.yaml";
  std::vector<std::uint64_t> seeds{1};
  std::vector<std::string> cameras{"cam2", "cam3"};
  long frames = 0;
  bool manual = false;
  bool json_out = false;
  bool no_refine = false;
  bool refresh_templates = false;
  bool director = false;
  bool pair_auto = false;  // --pair-auto: the editor's choice of pair, frame by frame
  double face_angle_weight = 0.3;
  bool trace = false;
  bool no_hint = false;
  bool no_views = false;
  bool appearance = false;
  double hint_max_px = 8.0;
  long reacquire_after = 1;  // as the editor (headpose.reacquire_after_s 0)
  std::string dump_dir;      // --dump: PNGs of the pair's head crops with projected features
  long dump_from = 0, dump_to = -1;
  std::vector<std::string> set_params;  // --set name=value: TrackerParams overrides
};

// The two offline directors of --director and their scores.
struct DirectorRun {
  roomcast::editor::Director rho_only, pose_aware;
  long scored = 0, rho_hits = 0, pose_hits = 0;
  DirectorRun(const roomcast::RoomConfig& room, const std::vector<std::string>& ids, double w)
      : rho_only(params(room, 0.0), ids), pose_aware(params(room, w), ids) {}
  static roomcast::editor::DirectorParams params(const roomcast::RoomConfig& room, double w) {
    roomcast::editor::DirectorParams p;
    p.min_shot_s = room.director.min_shot_s;
    p.switch_margin = room.director.switch_margin;
    p.switch_hold_s = room.director.switch_hold_s;
    p.lost_grace_s = room.director.lost_grace_s;
    p.wide_camera = room.director.wide_camera;
    p.face_angle_weight = w;
    return p;
  }
};

double wrapDeg(double a) {
  return std::remainder(a, 360.0);
}

double angleDeg(const cv::Vec3d& a, const cv::Vec3d& b) {
  return std::acos(std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) * 180 / kPi;
}

// A room-frame vector in the true head frame of `t` (right, forward, up; upright head).
cv::Vec3d inTrueHeadFrame(const cv::Vec3d& v, const roomcast::SceneTruth& t) {
  const cv::Vec3d fw = cv::normalize(t.facing);
  const cv::Vec3d rt = cv::normalize(fw.cross(cv::Vec3d(0, 0, 1))), up = rt.cross(fw);
  return {v.dot(rt), v.dot(fw), v.dot(up)};
}

struct SeedResult {
  json j;
  std::vector<double> pos, yaw, pitch, angle, ms;
  std::vector<double> acq_ms;  // automatic acquisitions (attempts included), per pair
  long eligible = 0, reliable_eligible = 0, frontal_scored = 0, frontal_hits = 0;
  int recoveries = 0, losses = 0, reacquisitions = 0, pair_changes = 0, acquisitions = 0,
      refinements = 0;
  long hinted = 0;
  long eligible_before_model = 0;          // frames both see the face before the model is acquired
  std::map<std::string, long> unreliable;  // counted frames without a reliable pose, by why
  long dir_scored = 0, dir_rho = 0, dir_pose = 0;
};

// --trace: one line per acquisition, against the truth: the head centre's offset (true head
// frame), the colour trackers' centre's, the pose's yaw and pitch errors, and per view the
// mean pixel distance of the acquired model's features (at the acquired pose) from the true
// ones, with the eye corners' and the mouth corners' mean signed offsets (x, y; what found
// the brows taken for the eyes: server/headpose/README.md (17)).
void traceAcquisition(long f, const char* what, const Acquisition& acq,
                      const roomcast::SceneTruth& t, const std::optional<cv::Vec3d>& head,
                      const std::vector<roomcast::CameraModel>& cams, const std::vector<int>& idx) {
  const cv::Vec3d e = inTrueHeadFrame(acq.pose.t - t.head_centre_m, t) * 1000.0;
  std::string colour = "no colour centre";
  if (head) {
    const cv::Vec3d h = inTrueHeadFrame(*head - t.head_centre_m, t) * 1000.0;
    colour = fmt::format("colour centre {:.0f} {:.0f} {:.0f} mm", h[0], h[1], h[2]);
  }
  double yaw = 0, pitch = 0;
  yawPitchDeg(acq.pose, yaw, pitch);
  std::string px = " feature px error";
  for (std::size_t k = 0; k < cams.size() && k < idx.size(); ++k) {
    const FeaturePixels p = projectModel(acq.model, acq.pose, cams[k]);
    const auto& truth_px = t.cameras[static_cast<std::size_t>(idx[k])].face_points_px;
    double sum = 0;
    int n = 0;
    for (int i = 0; i < kFeatureCount; ++i)
      if (std::isfinite(p[i].x) && std::isfinite(truth_px[static_cast<std::size_t>(i)].x)) {
        sum += cv::norm(p[i] - truth_px[static_cast<std::size_t>(i)]);
        ++n;
      }
    px += n ? fmt::format(" {}:{:.1f}", cams[k].id, sum / n) : fmt::format(" {}:-", cams[k].id);
    if (n == kFeatureCount) {
      cv::Point2d de(0, 0), dm(0, 0);
      for (int i = 0; i < kMouthLeft; ++i)
        de += (p[i] - truth_px[static_cast<std::size_t>(i)]) * 0.25;
      for (int i = kMouthLeft; i < kFeatureCount; ++i)
        dm += (p[i] - truth_px[static_cast<std::size_t>(i)]) * 0.5;
      px += fmt::format(" [eyes {:+.2f} {:+.2f} mouth {:+.2f} {:+.2f}]", de.x, de.y, dm.x, dm.y);
    }
  }
  std::cerr << fmt::format(
      "frame {} {} ({} view(s)): head centre off by {:.0f} {:.0f} {:.0f} mm (right/fwd/up), {}, "
      "yaw error {:.1f} pitch error {:.1f} deg,{}\n",
      f, what, acq.views, e[0], e[1], e[2], colour, wrapDeg(yaw - t.head_yaw_deg),
      pitch - t.head_pitch_deg, px);
}

SeedResult runSeed(const Options& opt, const roomcast::RoomConfig& room, std::uint64_t seed) {
  SeedResult out;
  const roomcast::SyntheticScene scene(room, seed);
  std::vector<int> idx;
  std::vector<roomcast::CameraModel> cams;
  auto usePair = [&](const std::vector<std::string>& pair_ids) {
    idx.clear();
    cams.clear();
    for (const auto& id : pair_ids) {
      const int i = scene.cameraIndex(id);
      if (i < 0) throw std::runtime_error(fmt::format("camera '{}' is not in {}", id, opt.scene));
      idx.push_back(i);
      cams.push_back(scene.cameras()[static_cast<std::size_t>(i)]);
    }
  };
  if (!opt.pair_auto) usePair(opt.cameras);
  // Default: two loops of the lecturer's path, so that the part of the path seen before an
  // acquisition (which needs a frontal view) is tracked on the second loop.
  const long frames = opt.frames > 0 ? opt.frames : 2 * static_cast<long>(scene.frameCount());
  TrackerParams params;
  params.refine_reprojection = !opt.no_refine;
  if (opt.refresh_templates) params.template_refresh_alpha = 0.1;
  params.use_appearance = opt.appearance;
  AcquisitionParams acq_params;
  for (const auto& kv : opt.set_params) roomcast::eval::applyHeadPoseSet(params, acq_params, kv);
  // --pair-auto: no tracker until two cameras track; a new one (a new model) per pair change.
  std::unique_ptr<HeadPoseTracker> tracker;
  if (!opt.pair_auto) tracker = std::make_unique<HeadPoseTracker>(cams, params);
  std::array<std::string, 2> pair;
  roomcast::UprightFaceDetector detector;
  std::vector<cv::Mat> images(idx.size());
  // --director: every room camera's colour tracker, enrolled from ground truth.
  std::vector<std::unique_ptr<roomcast::tracking::Tracker>> colour;
  std::vector<std::string> ids;
  std::unique_ptr<DirectorRun> dir;
  std::vector<cv::Mat> all_images(scene.cameras().size());
  {
    const auto tparams = roomcast::tracking::paramsFromSection(room.tracker);
    std::vector<roomcast::SceneTruth> truth;
    for (long f = 0; f < static_cast<long>(scene.frameCount()); ++f)
      truth.push_back(scene.truth(f));
    for (std::size_t c = 0; c < scene.cameras().size(); ++c) {
      ids.push_back(scene.cameras()[c].id);
      std::vector<roomcast::tracking::TargetModel> models = roomcast::eval::modelsOf(
          roomcast::eval::enrolFromTruth(scene, truth, static_cast<int>(c), tparams.layout));
      colour.push_back(models.empty()
                           ? nullptr
                           : roomcast::tracking::Tracker::create(tparams, std::move(models)));
    }
    if (opt.director) dir = std::make_unique<DirectorRun>(room, ids, opt.face_angle_weight);
  }
  long acquired_at = -1, attempts = 0, lost_frames = 0;
  int acq_views = 0;
  double acq_rms = 0;
  std::string acq_error;
  bool was_lost = false;
  for (long f = 0; f < frames; ++f) {
    const roomcast::SceneTruth t = scene.truth(f);
    std::vector<roomcast::editor::CameraView> views;
    std::vector<roomcast::CameraModel> tracking_cams;
    std::vector<cv::Point2d> tracking_px;
    std::vector<ViewHint> view_hints;  // the tracking colour trackers' best views
    std::vector<std::optional<cv::Point2d>> estimate_px(colour.size());  // E[S] while tracking
    {
      for (std::size_t c = 0; c < colour.size(); ++c) {
        roomcast::editor::CameraView v;
        v.camera_id = ids[c];
        v.online = true;
        if (colour[c]) {
          scene.render(f, static_cast<int>(c), all_images[c]);
          const auto tr = colour[c]->update(all_images[c]);
          v.tracking = tr.frame_ok && tr.status == roomcast::tracking::TrackStatus::Tracking;
          if (v.tracking) {
            tracking_cams.push_back(scene.cameras()[c]);
            tracking_px.emplace_back(tr.estimate.x, tr.estimate.y);
            estimate_px[c] = tracking_px.back();
          }
          for (const auto& sc : tr.scores)
            if (sc.view == "front") v.rho_front = sc.rho;
          if (v.tracking) {
            ViewHint h{scene.cameras()[c].centre(), tr.best_view};
            for (const auto& sc : tr.scores)
              if (sc.view == "front") h.front_rho = sc.rho_smoothed;
            view_hints.push_back(h);
          }
        }
        views.push_back(v);
      }
    }
    if (opt.pair_auto) {
      std::vector<std::pair<double, std::string>> tracking;
      for (const auto& v : views)
        if (v.tracking) tracking.emplace_back(v.rho_front, v.camera_id);
      const auto next = roomcast::editor::chooseHeadPosePair(pair, tracking);
      if (next != pair) {
        pair = next;
        ++out.pair_changes;
        if (opt.trace) std::cerr << fmt::format("frame {} pair '{}' '{}'\n", f, pair[0], pair[1]);
        if (tracker) {
          out.recoveries += tracker->recoveries();
          out.refinements += tracker->refinements();
        }
        tracker.reset();
        idx.clear();
        cams.clear();
        if (!pair[0].empty()) {
          usePair({pair[0], pair[1]});
          tracker = std::make_unique<HeadPoseTracker>(cams, params);
        }
        images.assign(idx.size(), cv::Mat());
        lost_frames = 0;
        was_lost = false;
      }
    }
    // The pair's frames (already rendered for the colour trackers when they have models).
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const auto c = static_cast<std::size_t>(idx[k]);
      if (colour[c])
        images[k] = all_images[c];
      else
        scene.render(f, idx[k], images[k]);
    }
    // The head centre (the head-pose tracker's hint, and the acquisition's head centre): as
    // the editor, the pair's two colour-tracker centres (E[S]) triangulated when both track
    // and agree; else (a fixed pair one of whose cameras does not track) those of all the
    // cameras that track, when they agree.
    std::optional<cv::Vec3d> head;
    std::vector<roomcast::CameraModel> hint_cams;
    std::vector<cv::Point2d> hint_px;
    for (int i : idx)
      if (const auto& e = estimate_px[static_cast<std::size_t>(i)]) {
        hint_cams.push_back(scene.cameras()[static_cast<std::size_t>(i)]);
        hint_px.push_back(*e);
      }
    if (hint_cams.size() < 2 || hint_cams.size() != idx.size()) {
      hint_cams = tracking_cams;
      hint_px = tracking_px;
    }
    if (hint_cams.size() >= 2)
      if (auto X = roomcast::triangulate(hint_cams, hint_px);
          X && roomcast::reprojectionRms(hint_cams, hint_px, *X) < opt.hint_max_px)
        head = X;
    if (head) ++out.hinted;
    // Both directors see the same colour trackers; the pose-aware one also the face angles
    // of this frame's reliable pose (set below, before update()).
    auto direct = [&](const HeadPoseResult* r) {
      if (!dir) return;
      std::map<std::string, double> angles;
      if (r && r->reliable)
        for (const auto& cam : scene.cameras()) angles[cam.id] = faceCameraAngleDeg(r->pose, cam);
      dir->pose_aware.setFaceAngles(std::move(angles));
      const auto now_us = static_cast<std::int64_t>(static_cast<double>(f) / scene.fps() * 1e6);
      dir->rho_only.update(now_us, views);
      dir->pose_aware.update(now_us, views);
      if (f < 2 * scene.fps() || t.most_frontal_camera.empty()) return;
      ++dir->scored;
      dir->rho_hits += dir->rho_only.onAir() == t.most_frontal_camera;
      dir->pose_hits += dir->pose_aware.onAir() == t.most_frontal_camera;
    };
    // Eligible frames: at least two of the tracker's cameras (--pair-auto: of the room's
    // cameras, whichever pair is chosen) see the face (front or side).
    int seeing = 0;
    if (opt.pair_auto)
      for (const auto& ct : t.cameras) seeing += ct.face_visible;
    else
      for (int i : idx) seeing += t.cameras[static_cast<std::size_t>(i)].face_visible;
    const bool both = seeing >= 2;
    if (!tracker) {  // --pair-auto with fewer than two tracking cameras: no pose
      out.eligible += both;
      if (both) ++out.unreliable["fewer than two colour trackers track"];
      direct(nullptr);
      continue;
    }
    if (!tracker->hasModel()) {
      out.eligible_before_model += both;
      if (both) ++out.unreliable["no facial model yet"];
      if (opt.manual && !both) {
        direct(nullptr);
        continue;
      }
      ++attempts;
      Acquisition acq;
      if (opt.manual) {
        std::vector<std::vector<cv::Point2d>> pts;
        for (int i : idx) pts.push_back(t.cameras[static_cast<std::size_t>(i)].face_points_px);
        acq = acquireFromPoints(cams, images, pts, acq_params);
      } else {
        const auto a0 = Clock::now();
        acq = acquireAutomatic(cams, images, detector, acq_params, head);
        out.acq_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a0).count());
      }
      if (acq.ok) acq_views = acq.views;
      if (!acq.ok) {
        acq_error = acq.error;
        direct(nullptr);
        continue;
      }
      tracker->setModel(acq.model, acq.pose);
      ++out.acquisitions;
      if (opt.trace) traceAcquisition(f, "acquired", acq, t, head, cams, idx);
      if (acquired_at < 0) acquired_at = f;
      acq_rms = acq.reprojection_rms_px;
      direct(nullptr);
      continue;
    }
    // Lost for a while: the model is acquired again (a new frontal view, new templates).
    if (!opt.manual && tracker->lost() && ++lost_frames >= opt.reacquire_after) {
      const auto a0 = Clock::now();
      const Acquisition acq = acquireAutomatic(cams, images, detector, acq_params, head);
      out.acq_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a0).count());
      if (acq.ok) {
        tracker->setModel(acq.model, acq.pose);
        ++out.reacquisitions;
        lost_frames = 0;
        if (opt.trace) traceAcquisition(f, "reacquired", acq, t, head, cams, idx);
      } else if (opt.trace) {
        std::cerr << fmt::format("frame {} reacquisition failed: {}\n", f, acq.error);
      }
    }
    if (!tracker->lost()) lost_frames = 0;
    if (head && !opt.no_hint) tracker->hintPosition(*head);
    if (!opt.no_views) tracker->hintViews(view_hints);
    const auto t0 = Clock::now();
    const HeadPoseResult r = tracker->track(images);
    out.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (r.status == HeadPoseStatus::kBadInput) throw std::runtime_error(r.error);
    direct(&r);
    if (!opt.dump_dir.empty() && f >= opt.dump_from && (opt.dump_to < 0 || f <= opt.dump_to))
      roomcast::eval::dumpHeadPoseFrame(opt.dump_dir, f, images, idx, t, *tracker, &r);
    if (!r.reliable && !was_lost) ++out.losses;
    was_lost = !r.reliable;
    if (both) {
      ++out.eligible;
      if (r.reliable) ++out.reliable_eligible;
      if (!r.reliable) ++out.unreliable[r.why_lost];
    }
    if (opt.trace) {
      std::string extra = head ? fmt::format(" hint_err {:.3f}", cv::norm(*head - t.head_centre_m))
                               : std::string(" no_hint");
      extra += fmt::format(" app {:.2f} feat", r.appearance);
      for (double v : r.feature_reliability) extra += fmt::format(" {:.2f}", v);
      extra += " px_err";
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const auto& ct = t.cameras[static_cast<std::size_t>(idx[k])];
        double e = 0;
        int n = 0;
        for (int i = 0; i < kFeatureCount; ++i) {
          const auto& a = ct.face_points_px[static_cast<std::size_t>(i)];
          const auto& b = r.projected_px[k][static_cast<std::size_t>(i)];
          if (std::isfinite(a.x) && std::isfinite(b.x)) {
            e += cv::norm(a - b);
            ++n;
          }
        }
        extra += fmt::format(" {:.1f}", n ? e / n : -1.0);
      }
      std::cerr << extra << " | ";
    }
    if (opt.trace) {
      // The model placed on the true face points (its own head frame), and what the features
      // give there: whether the templates can measure this frame at all.
      std::vector<cv::Vec3d> a, b;
      for (int i = 0; i < kFeatureCount; ++i) {
        a.push_back(tracker->model().points_m[static_cast<std::size_t>(i)]);
        b.push_back(t.face_points_m[static_cast<std::size_t>(i)]);
      }
      if (const auto truth_pose = fitRigid(a, b, std::vector<double>(kFeatureCount, 1.0))) {
        const HeadPoseResult o =
            tracker->probe(*truth_pose, 2 * tracker->params().search_radius_px);
        int n = 0;
        for (double v : o.feature_reliability) n += v > 0;
        std::cerr << fmt::format(" oracle rel {:.2f} feats {} ang_err {:.1f} | ", o.reliability, n,
                                 angleDeg(o.forward, t.facing));
      }
    }
    if (opt.trace) {
      const cv::Vec3d d = inTrueHeadFrame(r.position_m - t.head_centre_m, t) * 1000.0;
      std::cerr << fmt::format(
          "frame {}{} {} rel {:.2f} obs {} stereo {} pos_err {:.3f} ({:.0f} {:.0f} {:.0f} mm "
          "right/fwd/up) ang_err {:.1f} truth_angles "
          "{:.0f} {:.0f} est_angles {:.0f} {:.0f} pitch {:.1f} true {:.1f}{}\n",
          f, both ? "*" : "", statusName(r.status), r.reliability, r.observations,
          r.stereo_features, cv::norm(r.position_m - t.head_centre_m), d[0], d[1], d[2],
          angleDeg(r.forward, t.facing), t.cameras[static_cast<std::size_t>(idx[0])].face_angle_deg,
          t.cameras[static_cast<std::size_t>(idx[1])].face_angle_deg, r.face_angle_deg[0],
          r.face_angle_deg[1], r.pitch_deg, t.head_pitch_deg,
          r.recovered          ? " recovered"
          : r.why_lost.empty() ? ""
                               : " (" + r.why_lost + ")");
    }
    if (!r.reliable) continue;
    out.pos.push_back(cv::norm(r.position_m - t.head_centre_m));
    out.yaw.push_back(std::abs(wrapDeg(r.yaw_deg - t.head_yaw_deg)));
    out.pitch.push_back(std::abs(r.pitch_deg - t.head_pitch_deg));
    out.angle.push_back(angleDeg(r.forward, t.facing));
    // The camera the estimated face looks at most directly, among all the room's cameras.
    if (!t.most_frontal_camera.empty()) {
      std::string best;
      double best_a = 1e9;
      for (const auto& cam : scene.cameras()) {
        const double a = faceCameraAngleDeg(r.pose, cam);
        if (a < best_a) {
          best_a = a;
          best = cam.id;
        }
      }
      ++out.frontal_scored;
      out.frontal_hits += best == t.most_frontal_camera;
    }
  }
  if (tracker) {
    out.recoveries += tracker->recoveries();
    out.refinements += tracker->refinements();
  }
  json& j = out.j;
  if (dir) {
    auto share = [&](long hits) {
      return dir->scored ? static_cast<double>(hits) / static_cast<double>(dir->scored) : 0.0;
    };
    j["director"] = {{"frames", dir->scored},
                     {"face_angle_weight", opt.face_angle_weight},
                     {"on_most_frontal_rho_only", share(dir->rho_hits)},
                     {"on_most_frontal_pose_aware", share(dir->pose_hits)},
                     {"cuts_rho_only", dir->rho_only.cuts().size() - 1},
                     {"cuts_pose_aware", dir->pose_aware.cuts().size() - 1}};
    out.dir_scored = dir->scored;
    out.dir_rho = dir->rho_hits;
    out.dir_pose = dir->pose_hits;
  }
  j["seed"] = seed;
  j["frames"] = frames;
  j["acquisition"] = opt.manual ? "manual" : "automatic";
  j["acquired_frame"] = acquired_at;
  j["acquisition_attempts"] = attempts;
  j["acquisition_reprojection_px"] = acq_rms;
  j["acquisition_views"] = acq_views;
  if (acquired_at < 0) j["acquisition_error"] = acq_error;
  j["position_error_m"] = percentile(out.pos, 50);
  j["yaw_error_deg"] = percentile(out.yaw, 50);
  j["pitch_error_deg"] = percentile(out.pitch, 50);
  j["angle_error_deg"] = percentile(out.angle, 50);
  j["angle_error_p90_deg"] = percentile(out.angle, 90);
  j["reliable_frames"] = out.pos.size();
  // The figure: a reliable pose on the frames where both cameras see the face; the
  // frames before the model is acquired have none, so they count (as not tracked).
  const long eligible_all = out.eligible + out.eligible_before_model;
  j["both_see_face_frames"] = eligible_all;
  j["both_see_face_frames_before_model"] = out.eligible_before_model;
  j["tracked_fraction"] =
      eligible_all ? static_cast<double>(out.reliable_eligible) / static_cast<double>(eligible_all)
                   : 0.0;
  j["tracked_fraction_after_model"] =
      out.eligible ? static_cast<double>(out.reliable_eligible) / static_cast<double>(out.eligible)
                   : 0.0;
  j["losses"] = out.losses;
  j["unreliable_counted_frames"] = out.unreliable;
  j["recoveries"] = out.recoveries;
  j["reacquisitions"] = out.reacquisitions;
  j["acquisitions"] = out.acquisitions;
  j["refinements"] = out.refinements;
  if (opt.pair_auto) j["pair_changes"] = out.pair_changes;
  j["hinted_fraction"] = static_cast<double>(out.hinted) / static_cast<double>(frames);
  j["ms_per_frame"] = percentile(out.ms, 50);
  j["ms_per_frame_p95"] = percentile(out.ms, 95);
  // Not part of ms_per_frame: a frame with an acquisition attempt costs this besides.
  j["acquisition_calls"] = out.acq_ms.size();  // the first model and every reacquisition
  j["acquisition_ms"] = out.acq_ms.empty() ? 0.0 : percentile(out.acq_ms, 50);
  j["acquisition_ms_p95"] = out.acq_ms.empty() ? 0.0 : percentile(out.acq_ms, 95);
  j["frontal_camera_agreement"] = out.frontal_scored ? static_cast<double>(out.frontal_hits) /
                                                           static_cast<double>(out.frontal_scored)
                                                     : 0.0;
  return out;
}

int run(const Options& opt) {
  const roomcast::RoomConfig room = roomcast::loadRoomConfig(opt.scene);
  json runs = json::array();
  SeedResult all;
  for (std::uint64_t seed : opt.seeds) {
    SeedResult r = runSeed(opt, room, seed);
    runs.push_back(r.j);
    for (auto v : {&SeedResult::pos, &SeedResult::yaw, &SeedResult::pitch, &SeedResult::angle,
                   &SeedResult::ms})
      (all.*v).insert((all.*v).end(), (r.*v).begin(), (r.*v).end());
    all.eligible += r.eligible + r.eligible_before_model;
    all.reliable_eligible += r.reliable_eligible;
    all.frontal_scored += r.frontal_scored;
    all.frontal_hits += r.frontal_hits;
    all.recoveries += r.recoveries;
    all.reacquisitions += r.reacquisitions;
    all.losses += r.losses;
    all.dir_scored += r.dir_scored;
    all.dir_rho += r.dir_rho;
    all.dir_pose += r.dir_pose;
  }
  json j;
  j["scene"] = opt.scene;
  j["cameras"] = opt.pair_auto ? json("auto") : json(opt.cameras);
  j["seeds"] = runs;
  json& s = j["all"];
  s["position_error_m"] = percentile(all.pos, 50);
  s["yaw_error_deg"] = percentile(all.yaw, 50);
  s["pitch_error_deg"] = percentile(all.pitch, 50);
  s["angle_error_deg"] = percentile(all.angle, 50);
  s["tracked_fraction"] =
      all.eligible ? static_cast<double>(all.reliable_eligible) / static_cast<double>(all.eligible)
                   : 0.0;
  s["losses"] = all.losses;
  s["recoveries"] = all.recoveries;
  s["reacquisitions"] = all.reacquisitions;
  s["ms_per_frame"] = percentile(all.ms, 50);
  s["frontal_camera_agreement"] = all.frontal_scored ? static_cast<double>(all.frontal_hits) /
                                                           static_cast<double>(all.frontal_scored)
                                                     : 0.0;
  if (opt.director && all.dir_scored > 0) {
    s["on_most_frontal_rho_only"] =
        static_cast<double>(all.dir_rho) / static_cast<double>(all.dir_scored);
    s["on_most_frontal_pose_aware"] =
        static_cast<double>(all.dir_pose) / static_cast<double>(all.dir_scored);
  }
  s["goals"] = {{"position_error_m", 0.02},
                {"yaw_error_deg", 5.0},
                {"pitch_error_deg", 5.0},
                {"tracked_fraction", 0.9},
                {"ms_per_frame", 10.0}};
  if (opt.json_out) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "head pose, cameras "
            << (opt.pair_auto ? std::string("auto (the editor's pair)")
                              : fmt::format("{}", fmt::join(opt.cameras, ",")))
            << ", scene " << opt.scene << "\n";
  const char* keys[] = {"position_error_m", "yaw_error_deg",
                        "pitch_error_deg",  "angle_error_deg",
                        "tracked_fraction", "losses",
                        "recoveries",       "reacquisitions",
                        "ms_per_frame",     "frontal_camera_agreement"};
  std::cout << std::left << std::setw(28) << "seed";
  for (const auto& r : runs) std::cout << std::setw(10) << r["seed"].get<std::uint64_t>();
  std::cout << std::setw(10) << "all"
            << "goal\n";
  std::vector<std::string> rows(std::begin(keys), std::end(keys));
  if (opt.director) {
    rows.push_back("on_most_frontal_rho_only");
    rows.push_back("on_most_frontal_pose_aware");
    for (auto& r : runs) {
      r["on_most_frontal_rho_only"] = r["director"]["on_most_frontal_rho_only"];
      r["on_most_frontal_pose_aware"] = r["director"]["on_most_frontal_pose_aware"];
    }
  }
  for (const std::string& k : rows) {
    std::cout << std::setw(28) << k;
    auto cell = [](const json& v) {
      std::ostringstream o;
      if (v.is_number_float())
        o << std::setprecision(3) << v.get<double>();
      else
        o << v;
      return o.str();
    };
    for (const auto& r : runs) std::cout << std::setw(10) << cell(r[k]);
    std::cout << std::setw(10) << cell(s[k]) << (s["goals"].contains(k) ? cell(s["goals"][k]) : "")
              << "\n";
  }
  for (const auto& r : runs)
    std::cout << "seed " << r["seed"] << ": " << r["acquisition"].get<std::string>()
              << " acquisition (" << r["acquisition_views"] << " view(s)) at frame "
              << r["acquired_frame"] << " after " << r["acquisition_attempts"] << " attempt(s)"
              << (r.contains("acquisition_error")
                      ? ", last error: " + r["acquisition_error"].get<std::string>()
                      : "")
              << "\n";
  return 0;
}

roomcast::eval::Registrar registrar(
    "headpose",
    "3-D head pose from a calibrated camera pair on the synthetic classroom vs ground truth",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto opt = std::make_shared<Options>();
      app.add_option("--scene", opt->scene, "room file of the synthetic classroom")
          ->check(CLI::ExistingFile)
          ->capture_default_str();
      app.add_option("--seed", opt->seeds, "scene seed(s), e.g. --seed 1,2,3")
          ->delimiter(',')
          ->capture_default_str();
      app.add_option("--cameras", opt->cameras, "the cameras the head-pose tracker uses")
          ->delimiter(',')
          ->capture_default_str();
      app.add_flag("--pair-auto", opt->pair_auto,
                   "choose the pair frame by frame as the editor does (the two tracking cameras "
                   "with the best front rho; a change means a new model), instead of --cameras; "
                   "the counted frames are then those where two of the room's cameras see the "
                   "face");
      app.add_option("--frames", opt->frames, "frames per seed (0 = twice the scene's duration)");
      app.add_flag("--manual", opt->manual,
                   "acquire the model from the ground-truth image points (the seed's manual mode)");
      app.add_flag("--no-refine", opt->no_refine,
                   "3-D spring fit only, without the 2-D reprojection refinement");
      app.add_flag("--refresh-templates", opt->refresh_templates,
                   "blend the feature templates at the fitted pose every reliable frame "
                   "(template_refresh_alpha 0.1; the default is fixed templates, the seed's fixed "
                   "model)");
      app.add_flag("--director", opt->director,
                   "also compare the rho-only and the pose-aware director (colour trackers of "
                   "every room camera)");
      app.add_option("--face-angle-weight", opt->face_angle_weight,
                     "w in the pose-aware score rho + w cos(face angle)")
          ->capture_default_str();
      app.add_flag(
          "--appearance", opt->appearance,
          "error recovery with the learnt head appearance (TrackerParams::use_appearance)");
      app.add_flag("--no-hint", opt->no_hint,
                   "do not give the tracker the colour trackers' head centre every frame");
      app.add_flag(
          "--no-views", opt->no_views,
          "do not give the tracker the colour trackers' best views (front/side/back) every "
          "frame");
      app.add_option("--reacquire-after", opt->reacquire_after,
                     "frames lost before the model is acquired again")
          ->capture_default_str();
      app.add_flag("--trace", opt->trace,
                   "one line per frame on stderr (with the features measured at the true pose: "
                   "'oracle'; 'frame N*' = a counted frame)");
      app.add_option("--set", opt->set_params,
                     "override a tracker parameter, name=value (repeatable), e.g. "
                     "--set reliability_threshold=0.3");
      app.add_option("--dump", opt->dump_dir,
                     "write a PNG per tracked frame to this folder (head crops, features, "
                     "templates)");
      app.add_option("--dump-from", opt->dump_from, "first frame --dump writes");
      app.add_option("--dump-to", opt->dump_to, "last frame --dump writes (-1 = all)");
      app.add_flag("--json", opt->json_out, "one JSON object instead of a table");
      return [opt]() -> int {
        if (opt->cameras.size() < 2) {
          std::cerr << "roomcast-eval headpose: --cameras needs at least two cameras\n";
          return 2;
        }
        try {
          return run(*opt);
        } catch (const std::exception& e) {
          std::cerr << "roomcast-eval headpose: " << e.what() << "\n";
          return 1;
        }
      };
    });

}  // namespace

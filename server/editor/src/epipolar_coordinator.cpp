#include "roomcast/editor/epipolar_coordinator.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

bool finite(double v) {
  return std::isfinite(v);
}

// The part of line l inside the image [0, w-1] x [0, h-1]: its two end points.
std::optional<std::pair<cv::Point2d, cv::Point2d>> clipToImage(const Line2d& l, cv::Size size) {
  const double w = size.width - 1.0, h = size.height - 1.0;
  std::vector<cv::Point2d> pts;
  auto add = [&](double x, double y) {
    if (x < -1e-9 || x > w + 1e-9 || y < -1e-9 || y > h + 1e-9) return;
    for (const auto& p : pts)
      if (std::hypot(p.x - x, p.y - y) < 1e-6) return;
    pts.emplace_back(x, y);
  };
  if (std::abs(l.b) > 1e-12) {  // crossings of the left and right borders
    add(0, -l.c / l.b);
    add(w, -(l.a * w + l.c) / l.b);
  }
  if (std::abs(l.a) > 1e-12) {  // crossings of the top and bottom borders
    add(-l.c / l.a, 0);
    add(-(l.b * h + l.c) / l.a, h);
  }
  if (pts.size() < 2) return std::nullopt;
  // The two points furthest apart (a corner crossing can yield three).
  std::pair<cv::Point2d, cv::Point2d> best{pts[0], pts[1]};
  double best_d = -1;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j) {
      const double d = std::hypot(pts[i].x - pts[j].x, pts[i].y - pts[j].y);
      if (d > best_d) {
        best_d = d;
        best = {pts[i], pts[j]};
      }
    }
  if (best_d < 1.0) return std::nullopt;
  return best;
}

std::optional<Line2d> lineThrough(const cv::Point2d& p, const cv::Point2d& q) {
  const double a = q.y - p.y, b = p.x - q.x;
  const double n = std::hypot(a, b);
  if (n < 1e-9) return std::nullopt;
  Line2d l{a / n, b / n, 0};
  l.c = -(l.a * p.x + l.b * p.y);
  return l;
}

double depth(const CameraModel& cam, const cv::Vec3d& world) {
  return (cam.R * world + cam.t)[2];
}

// A KIND_POINT hint for `target` at p with covariance (cxx, cxy, cyy) px^2, expected head
// half axes (hx, hy), from the observations `from` at capture time `ref_us`.
v1::ReinitHint pointHintAt(const CameraModel& target, const cv::Point2d& p, double cxx, double cxy,
                           double cyy, double hx, double hy, double line_sigma_px, double fraction,
                           std::int64_t ref_us, const std::vector<TrackObservation>& from) {
  v1::ReinitHint hint;
  hint.set_camera_id(target.id);
  hint.set_kind(v1::ReinitHint::KIND_POINT);
  hint.set_x_px(static_cast<float>(p.x));
  hint.set_y_px(static_cast<float>(p.y));
  hint.set_cov_xx(static_cast<float>(cxx));
  hint.set_cov_xy(static_cast<float>(cxy));
  hint.set_cov_yy(static_cast<float>(cyy));
  hint.set_hx_px(static_cast<float>(hx));
  hint.set_hy_px(static_cast<float>(hy));
  hint.set_line_sigma_px(static_cast<float>(line_sigma_px));
  hint.set_fraction(static_cast<float>(fraction));
  hint.set_ref_capture_time_us(ref_us);
  for (const auto& o : from) hint.add_from_cameras(o.camera_id);
  return hint;
}

}  // namespace

EpipolarCoordinator::EpipolarCoordinator(EpipolarParams params, std::vector<CameraModel> cameras)
    : params_(params),
      cameras_(std::move(cameras)),
      floor_(params.floor_area_m),
      track_(params.track) {
  if (floor_[0] > floor_[2] || floor_[1] > floor_[3]) floor_ = {-1e300, -1e300, 1e300, 1e300};
}

const CameraModel* EpipolarCoordinator::camera(const std::string& id) const {
  for (const auto& c : cameras_)
    if (c.id == id) return &c;
  return nullptr;
}

void EpipolarCoordinator::setCamera(const CameraModel& camera) {
  for (auto& c : cameras_)
    if (c.id == camera.id) {
      c = camera;
      return;
    }
  cameras_.push_back(camera);
}

void EpipolarCoordinator::removeCamera(const std::string& id) {
  std::erase_if(cameras_, [&](const CameraModel& c) { return c.id == id; });
}

std::optional<v1::ReinitHint> EpipolarCoordinator::lineHint(const CameraModel& target,
                                                            const TrackObservation& from) const {
  const CameraModel* src = camera(from.camera_id);
  if (!src) return std::nullopt;
  const Line2d ideal = epipolarLine(*src, target, {from.x_px, from.y_px});
  if (!finite(ideal.a) || !finite(ideal.b) || !finite(ideal.c) ||
      std::hypot(ideal.a, ideal.b) < 0.5)
    return std::nullopt;  // coincident centres: no epipolar geometry
  const auto segment = clipToImage(ideal, target.image_size);
  if (!segment) return std::nullopt;  // the line misses the image
  // The line lives in the ideal (undistorted) image; the worker's pixels are distorted. The
  // distorted chord through the two image-border points is the straight line closest to the
  // (slightly curved) distorted epipolar curve over the visible part.
  const auto line =
      lineThrough(target.distortPixel(segment->first), target.distortPixel(segment->second));
  if (!line) return std::nullopt;
  v1::ReinitHint hint;
  hint.set_camera_id(target.id);
  hint.set_kind(v1::ReinitHint::KIND_LINE);
  hint.set_line_a(line->a);
  hint.set_line_b(line->b);
  hint.set_line_c(line->c);
  hint.set_line_sigma_px(static_cast<float>(params_.line_sigma_px));
  hint.set_fraction(static_cast<float>(params_.hint_fraction));
  hint.set_ref_capture_time_us(from.capture_time_us);
  hint.add_from_cameras(from.camera_id);
  return hint;
}

std::optional<v1::ReinitHint> EpipolarCoordinator::pointHint(
    const CameraModel& target, const std::vector<TrackObservation>& from) const {
  std::vector<CameraModel> cams;
  std::vector<cv::Point2d> pixels;
  std::int64_t ref_us = 0;
  for (const auto& o : from) {
    const CameraModel* c = camera(o.camera_id);
    if (!c) continue;
    cams.push_back(*c);
    pixels.emplace_back(o.x_px, o.y_px);
    ref_us = std::max(ref_us, o.capture_time_us);
  }
  if (cams.size() < 2) return std::nullopt;
  const auto world = triangulate(cams, pixels);
  if (!world) return std::nullopt;
  for (const auto& c : cams)
    if (depth(c, *world) <= 0) return std::nullopt;  // inconsistent estimates
  const double z_target = depth(target, *world);
  const auto p = target.project(*world);
  if (!p || z_target <= 0) return std::nullopt;  // behind the lost camera

  // Covariance: each tracker's estimate is taken as uncertain by line_sigma_px per axis;
  // central differences through triangulate + project give the Jacobian's columns.
  const double sigma = params_.line_sigma_px;
  double cxx = 0, cxy = 0, cyy = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    for (int axis = 0; axis < 2; ++axis) {
      auto plus = pixels, minus = pixels;
      (axis == 0 ? plus[i].x : plus[i].y) += sigma;
      (axis == 0 ? minus[i].x : minus[i].y) -= sigma;
      const auto wp = triangulate(cams, plus), wm = triangulate(cams, minus);
      if (!wp || !wm) continue;
      const auto pp = target.project(*wp), pm = target.project(*wm);
      if (!pp || !pm) continue;
      const double dx = (pp->x - pm->x) * 0.5, dy = (pp->y - pm->y) * 0.5;
      cxx += dx * dx;
      cxy += dx * dy;
      cyy += dy * dy;
    }
  }
  // Views that disagree (tracking error, pairing error) widen the point isotropically; a
  // floor keeps the covariance positive definite.
  const double rms = reprojectionRms(cams, pixels, *world);
  const double iso = rms * rms + 0.25 * sigma * sigma;
  cxx += iso;
  cyy += iso;

  // Expected head size: the 3-D head radius seen by the trackers, at the lost camera's depth.
  double rx = 0, ry = 0;
  int n = 0;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const double z = depth(cams[i], *world);
    if (from[i].hx_px <= 0 || from[i].hy_px <= 0) continue;
    rx += from[i].hx_px * z / cams[i].K(0, 0);
    ry += from[i].hy_px * z / cams[i].K(1, 1);
    ++n;
  }
  double hx = 0, hy = 0;
  if (n > 0) {
    hx = rx / n * target.K(0, 0) / z_target;
    hy = ry / n * target.K(1, 1) / z_target;
  }
  // A head centre further than its own size outside the image cannot be re-acquired there.
  const double mx = std::max(hx, sigma), my = std::max(hy, sigma);
  if (p->x < -mx || p->y < -my || p->x > target.image_size.width - 1 + mx ||
      p->y > target.image_size.height - 1 + my)
    return std::nullopt;
  if (!finite(p->x) || !finite(p->y) || !finite(cxx) || !finite(cxy) || !finite(cyy))
    return std::nullopt;

  return pointHintAt(target, *p, cxx, cxy, cyy, hx, hy, sigma, params_.hint_fraction, ref_us, from);
}

std::optional<v1::ReinitHint> EpipolarCoordinator::hintFor(
    const std::string& target, const std::vector<TrackObservation>& tracking) const {
  const CameraModel* cam = camera(target);
  if (!cam) return std::nullopt;
  std::vector<TrackObservation> from;
  for (const auto& o : tracking)
    if (o.camera_id != target && o.status == v1::TRACK_STATUS_TRACKING && camera(o.camera_id) &&
        finite(o.x_px) && finite(o.y_px))
      from.push_back(o);
  if (from.empty()) return std::nullopt;
  if (from.size() >= 2)
    if (auto hint = pointHint(*cam, from)) return hint;
  // One tracker, or a degenerate triangulation: the line of the most recent estimate.
  const auto newest = std::max_element(from.begin(), from.end(), [](const auto& a, const auto& b) {
    return a.capture_time_us < b.capture_time_us;
  });
  return lineHint(*cam, *newest);
}

const char* toString(Agreement a) {
  switch (a) {
    case Agreement::Confirmed:
      return "confirmed";
    case Agreement::Unconfirmed:
      return "unconfirmed";
    case Agreement::Unknown:
      break;
  }
  return "unknown";
}

double EpipolarCoordinator::tolerancePx(double r_px) const {
  return std::max(params_.disagreement_sigmas * params_.line_sigma_px, 2.0 * r_px) +
         params_.calibration_error_px;
}

namespace {

// One camera's candidate in the consensus.
struct Cand {
  std::size_t obs = 0;  // index into the moment
  const CameraModel* cam = nullptr;
  double x = 0, y = 0, r = 0;  // centre, radius (px: the larger half axis)
  double quality = 0;          // what it counts for: camera weight x appearance
};

}  // namespace

// A head two cameras agree on this far from the winning set's is another one (a person).
constexpr double kOtherHeadM = 0.35;

Consensus EpipolarCoordinator::findConsensus(const std::vector<TrackObservation>& moment) {
  Consensus c;
  std::int64_t t_us = 0;
  for (const auto& o : moment) t_us = std::max(t_us, o.capture_time_us);
  c.time_us = t_us;
  // Candidates: E[S] and the heavier hypotheses of every tracking, calibrated camera.
  std::vector<std::vector<Cand>> per_cam;
  for (std::size_t i = 0; i < moment.size(); ++i) {
    const TrackObservation& o = moment[i];
    const CameraModel* cam = camera(o.camera_id);
    if (!cam || o.status != v1::TRACK_STATUS_TRACKING) continue;
    const double weight = o.person_evidence < 0 ? 1.0 : 0.5 + o.person_evidence;
    std::vector<Cand> cands;
    auto add = [&](double x, double y, double hx, double hy, double rho) {
      if (!finite(x) || !finite(y) || !(hx > 0) || !(hy > 0) || !finite(hx) || !finite(hy)) return;
      const double r = std::max(hx, hy);
      for (const Cand& k : cands)
        if (std::hypot(k.x - x, k.y - y) < 0.5 * r) return;  // the same place
      cands.push_back({i, cam, x, y, r, weight * (0.5 + 0.5 * std::clamp(rho, 0.0, 1.0))});
    };
    add(o.x_px, o.y_px, o.hx_px, o.hy_px, o.rho);
    for (const auto& h : o.hypotheses)
      if (h.weight >= 0.05 && cands.size() < 4) add(h.x_px, h.y_px, h.hx_px, h.hy_px, h.rho);
    if (!cands.empty()) per_cam.push_back(std::move(cands));
  }

  const auto predicted = track_.predict(t_us);
  const double gate = params_.track_gate_m + 3.0 * (predicted ? track_.positionSigma(t_us) : 0.0);
  // What continuing the track is worth: the full weight on the prediction, none at the gate.
  auto continuity = [&](double d_m) {
    const double u = d_m / gate;
    return params_.continuity_weight * std::max(0.0, 1.0 - u * u);
  };
  // Whether X is a head for candidate k: in front, near it in the image, of a head's size.
  auto radiusAt = [](const Cand& k, const cv::Vec3d& X) {
    return k.r * depth(*k.cam, X) / k.cam->K(0, 0);
  };
  auto fits = [&](const Cand& k, const cv::Vec3d& X) {
    if (depth(*k.cam, X) <= 0) return false;
    const auto p = k.cam->project(X);
    if (!p || std::hypot(p->x - k.x, p->y - k.y) > tolerancePx(k.r)) return false;
    const double r = radiusAt(k, X);
    return r >= params_.head_radius_m[0] && r <= params_.head_radius_m[1];
  };
  auto isHeadPlace = [&](const cv::Vec3d& X) {
    return finite(X[0]) && finite(X[1]) && finite(X[2]) && X[2] >= params_.head_height_m[0] &&
           X[2] <= params_.head_height_m[1] && X[0] >= floor_[0] && X[0] <= floor_[2] &&
           X[1] >= floor_[1] && X[1] <= floor_[3];
  };
  struct Best {
    double score = 0;
    cv::Vec3d X;
    std::vector<const Cand*> set;
    bool continues = false;
  } best;
  std::vector<cv::Vec3d> heads;  // every set that is one head (Consensus::other_heads_m)
  // Triangulates `set`, checks it is one head, and scores it.
  auto evaluate = [&](std::vector<const Cand*> set) {
    std::vector<CameraModel> cams;
    std::vector<cv::Point2d> px;
    for (const Cand* k : set) {
      cams.push_back(*k->cam);
      px.emplace_back(k->x, k->y);
    }
    const auto X = triangulate(cams, px);
    if (!X || !isHeadPlace(*X)) return;
    // Each candidate counts by its quality, less the closer the set only just fits it; head
    // radii that differ between the views count against the set (two views always meet
    // somewhere, a look-alike's ray at the wrong depth implies another head size).
    double rmin = 1e300, rmax = 0, score = 0;
    for (const Cand* k : set) {
      if (!fits(*k, *X)) return;
      const double r = radiusAt(*k, *X);
      rmin = std::min(rmin, r);
      rmax = std::max(rmax, r);
      const auto p = k->cam->project(*X);
      const double d = std::hypot(p->x - k->x, p->y - k->y) / tolerancePx(k->r);
      score += k->quality * (1.0 - 0.5 * d);
    }
    if (rmax > params_.max_radius_ratio * rmin) return;
    heads.push_back(*X);
    score -= 0.5 * std::log(rmax / rmin);
    bool continues = false;
    if (predicted && cv::norm(*X - *predicted) <= gate) {
      score += continuity(cv::norm(*X - *predicted));
      continues = true;
    }
    if (score > best.score) best = {score, *X, std::move(set), continues};
  };
  for (std::size_t i = 0; i < per_cam.size(); ++i)
    for (std::size_t j = i + 1; j < per_cam.size(); ++j)
      for (const Cand& a : per_cam[i])
        for (const Cand& b : per_cam[j]) {
          std::vector<CameraModel> pair{*a.cam, *b.cam};
          const auto X = triangulate(pair, {{a.x, a.y}, {b.x, b.y}});
          if (!X || !isHeadPlace(*X) || !fits(a, *X) || !fits(b, *X)) continue;
          // The other cameras' candidates that agree with the pair join it (their closest).
          std::vector<const Cand*> set{&a, &b};
          for (std::size_t k = 0; k < per_cam.size(); ++k) {
            if (k == i || k == j) continue;
            const Cand* join = nullptr;
            double join_d = 1e300;
            for (const Cand& m : per_cam[k]) {
              if (!fits(m, *X)) continue;
              const auto p = m.cam->project(*X);
              const double d = std::hypot(p->x - m.x, p->y - m.y);
              if (d < join_d) join_d = d, join = &m;
            }
            if (join) set.push_back(join);
          }
          evaluate(std::move(set));
        }
  // One camera and the track: the point of its candidate's ray nearest the prediction.
  if (predicted) {
    for (const auto& cands : per_cam)
      for (const Cand& k : cands) {
        const cv::Vec3d C = k.cam->centre();
        const cv::Vec3d d = k.cam->rayDirection({k.x, k.y});
        const double s = (*predicted - C).dot(d) / std::max(1e-12, d.dot(d));
        if (s <= 0) continue;
        const cv::Vec3d X = C + s * d;
        if (!isHeadPlace(X) || !fits(k, X) || cv::norm(X - *predicted) > gate) continue;
        const double score = 0.5 * k.quality + continuity(cv::norm(X - *predicted));
        if (score > best.score) best = {score, X, {&k}, true};
      }
  }
  // Nobody continues the track, a set elsewhere agrees: after reacquire_after_s without
  // support the person is there (re-found); before, it may be look-alikes agreeing while the
  // person is briefly hidden.
  const bool competing =
      !best.set.empty() && !best.continues && predicted &&
      static_cast<double>(t_us - track_.lastUpdateUs()) * 1e-6 < params_.reacquire_after_s;
  for (const cv::Vec3d& X : heads) {
    if (!best.set.empty() && cv::norm(X - best.X) <= kOtherHeadM) continue;
    const bool seen = std::any_of(c.other_heads_m.begin(), c.other_heads_m.end(),
                                  [&](const cv::Vec3d& o) { return cv::norm(o - X) < 0.2; });
    if (!seen) c.other_heads_m.push_back(X);
  }
  agreeing_obs_.clear();
  if (best.set.empty() || competing) {
    // No camera of this moment places the head (the moments of unsynchronised cameras often
    // hold one camera): while the track lives, the cameras are judged against its prediction.
    if (!predicted) return c;
    c.valid = true;
    c.head_m = *predicted;
  } else {
    // The 3-D track: its measurement error is the calibration's at the cameras' depths.
    double sigma_m = 0;
    for (const Cand* k : best.set)
      sigma_m = std::max(sigma_m, (params_.line_sigma_px + params_.calibration_error_px) *
                                      depth(*k->cam, best.X) / k->cam->K(0, 0));
    if (!best.continues && track_.alive(t_us)) track_.reset();
    track_.update(t_us, best.X, std::max(sigma_m, 0.01));
    c.valid = true;
    c.head_m = track_.predict(t_us).value_or(best.X);
    c.score = best.score;
    c.continues_track = best.continues;
  }
  for (const Cand* k : competing ? std::vector<const Cand*>{} : best.set) {
    TrackObservation o = moment[k->obs];
    o.x_px = k->x;
    o.y_px = k->y;
    c.agreeing.push_back(o.camera_id);
    agreeing_obs_.push_back(std::move(o));
  }
  for (const auto& o : moment) {
    const CameraModel* cam = camera(o.camera_id);
    Agreement a = Agreement::Unknown;
    if (cam && o.status == v1::TRACK_STATUS_TRACKING && finite(o.x_px) && finite(o.y_px)) {
      const auto p = cam->project(c.head_m);
      if (p && depth(*cam, c.head_m) > 0) {
        const double d = std::hypot(p->x - o.x_px, p->y - o.y_px);
        c.residual_px[o.camera_id] = d;
        a = d <= tolerancePx(std::max(o.hx_px, o.hy_px)) ? Agreement::Confirmed
                                                         : Agreement::Unconfirmed;
      } else {
        a = Agreement::Unconfirmed;  // it tracks, but the head is behind it
      }
    }
    c.cameras[o.camera_id] = a;
    c.judged_us[o.camera_id] = o.capture_time_us;
  }
  return c;
}

std::optional<v1::ReinitHint> EpipolarCoordinator::consensusHint(const CameraModel& target) const {
  std::vector<TrackObservation> from;
  for (const auto& o : agreeing_obs_)
    if (o.camera_id != target.id) from.push_back(o);
  if (from.size() >= 2)
    if (auto hint = pointHint(target, from)) return hint;
  // One camera, or the target is one of two: the track's head, its uncertainty projected.
  const auto head = headAt(target, 0.0);
  if (!head) return std::nullopt;
  const cv::Point2d p(head->x_px, head->y_px);
  const double z = depth(target, consensus_.head_m), f = target.K(0, 0);
  const double hx = head->hx_px, hy = head->hy_px;
  const double sm = track_.positionSigma(consensus_.time_us) * f / z;
  const double sp = params_.line_sigma_px + params_.calibration_error_px;
  const double var = sm * sm + sp * sp;
  if (p.x < -hx || p.y < -hy || p.x > target.image_size.width - 1 + hx ||
      p.y > target.image_size.height - 1 + hy || !finite(var))
    return std::nullopt;
  return pointHintAt(target, p, var, 0.0, var, hx, hy, params_.line_sigma_px, params_.hint_fraction,
                     consensus_.time_us, agreeing_obs_);
}

std::optional<HeadInImage> EpipolarCoordinator::headAt(const CameraModel& target,
                                                       double frame_s) const {
  if (!consensus_.valid) return std::nullopt;
  const auto p = target.project(consensus_.head_m);
  const double z = depth(target, consensus_.head_m);
  if (!p || z <= 0) return std::nullopt;
  const double f = target.K(0, 0);
  const double radius_m = 0.5 * (params_.head_radius_m[0] + params_.head_radius_m[1]);
  HeadInImage h{p->x, p->y, radius_m * f / z, radius_m * target.K(1, 1) / z};
  for (const auto& o : agreeing_obs_)  // the size the agreeing trackers see, at this depth
    if (const CameraModel* c = camera(o.camera_id); c && o.hx_px > 0 && o.hy_px > 0) {
      const double zo = depth(*c, consensus_.head_m);
      h.hx_px = o.hx_px * zo / c->K(0, 0) * f / z;
      h.hy_px = o.hy_px * zo / c->K(1, 1) * target.K(1, 1) / z;
      break;
    }
  if (frame_s > 0) {
    if (const auto q = target.project(consensus_.head_m + track_.velocity() * frame_s)) {
      h.vx_px = q->x - p->x;
      h.vy_px = q->y - p->y;
    }
  }
  return h;
}

std::optional<HeadInImage> EpipolarCoordinator::headIn(const std::string& id,
                                                       double frame_s) const {
  const CameraModel* target = camera(id);
  if (!target) return std::nullopt;
  return headAt(*target, frame_s);
}

std::optional<cv::Point2d> EpipolarCoordinator::project(const std::string& id,
                                                        const cv::Vec3d& point_m) const {
  const CameraModel* target = camera(id);
  if (!target || depth(*target, point_m) <= 0) return std::nullopt;
  return target->project(point_m);
}

Agreement EpipolarCoordinator::agreement(const std::string& camera, std::int64_t now_us,
                                         std::int64_t max_age_us) const {
  if (!consensus_.valid || now_us - consensus_.time_us > max_age_us) return Agreement::Unknown;
  const auto it = consensus_.cameras.find(camera);
  if (it == consensus_.cameras.end()) return Agreement::Unknown;
  const auto judged = consensus_.judged_us.find(camera);
  if (judged == consensus_.judged_us.end() || now_us - judged->second > max_age_us)
    return Agreement::Unknown;
  return it->second;
}

std::vector<v1::ReinitHint> EpipolarCoordinator::update(
    std::int64_t now_us, const std::vector<TrackObservation>& moment) {
  std::vector<v1::ReinitHint> hints;
  if (!params_.enabled) return hints;
  ++rounds_;
  Consensus next = findConsensus(moment);
  // A camera missing from this moment keeps its newest verdict (agreement() ages it).
  if (next.valid && consensus_.valid)
    for (const auto& [cam, a] : consensus_.cameras)
      if (!next.cameras.count(cam)) {
        next.cameras[cam] = a;
        next.judged_us[cam] = consensus_.judged_us[cam];
        if (const auto r = consensus_.residual_px.find(cam); r != consensus_.residual_px.end())
          next.residual_px[cam] = r->second;
      }
  consensus_ = std::move(next);
  if (params_.hint_rate_hz <= 0) return hints;
  const auto period_us = static_cast<std::int64_t>(1e6 / params_.hint_rate_hz);
  for (const auto& o : moment) {
    const bool helpless =
        o.status == v1::TRACK_STATUS_SEARCHING || o.status == v1::TRACK_STATUS_LOST;
    const bool unconfirmed = params_.disagreement_sigmas > 0 && consensus_.valid &&
                             consensus_.cameras[o.camera_id] == Agreement::Unconfirmed;
    if (!helpless && !unconfirmed) continue;
    // next_hint_us_ advances by whole periods, so moments arriving at a frame rate that is
    // not a multiple of the hint rate still average hint_rate_hz.
    auto next = next_hint_us_.find(o.camera_id);
    if (next != next_hint_us_.end() && now_us < next->second) continue;
    const CameraModel* target = camera(o.camera_id);
    if (!target) continue;
    auto hint = consensus_.valid ? consensusHint(*target) : hintFor(o.camera_id, moment);
    if (!hint) continue;
    // A camera sure of a look-alike needs most of its samples moved: with a few, both places
    // score alike (a look-alike's face vs the target's turned head) and E[S] falls between.
    // Only two other cameras that agree move most of them: a head placed by one camera and
    // the track may be the track's own drift, so then the usual fraction (the camera keeps
    // most of its samples where it is).
    std::size_t others = 0;
    for (const auto& a : agreeing_obs_) others += a.camera_id != o.camera_id ? 1 : 0;
    if (!helpless && (others >= 2 || !consensus_.valid))
      hint->set_fraction(static_cast<float>(params_.disagreement_fraction));
    if (next == next_hint_us_.end() || now_us - next->second >= period_us)
      next_hint_us_[o.camera_id] = now_us + period_us;
    else
      next->second += period_us;
    ++hints_sent_;
    hints.push_back(std::move(*hint));
  }
  return hints;
}

}  // namespace roomcast::editor

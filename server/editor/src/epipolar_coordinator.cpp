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

}  // namespace

EpipolarCoordinator::EpipolarCoordinator(EpipolarParams params, std::vector<CameraModel> cameras)
    : params_(params), cameras_(std::move(cameras)) {}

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

  v1::ReinitHint hint;
  hint.set_camera_id(target.id);
  hint.set_kind(v1::ReinitHint::KIND_POINT);
  hint.set_x_px(static_cast<float>(p->x));
  hint.set_y_px(static_cast<float>(p->y));
  hint.set_cov_xx(static_cast<float>(cxx));
  hint.set_cov_xy(static_cast<float>(cxy));
  hint.set_cov_yy(static_cast<float>(cyy));
  hint.set_hx_px(static_cast<float>(hx));
  hint.set_hy_px(static_cast<float>(hy));
  hint.set_line_sigma_px(static_cast<float>(sigma));
  hint.set_fraction(static_cast<float>(params_.hint_fraction));
  hint.set_ref_capture_time_us(ref_us);
  for (const auto& o : from) hint.add_from_cameras(o.camera_id);
  return hint;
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

std::optional<std::string> EpipolarCoordinator::outlier(
    const std::vector<TrackObservation>& moment) const {
  std::vector<const TrackObservation*> tracking;
  for (const auto& o : moment)
    if (o.status == v1::TRACK_STATUS_TRACKING && camera(o.camera_id) && finite(o.x_px) &&
        finite(o.y_px) && o.hx_px > 0 && o.hy_px > 0)
      tracking.push_back(&o);
  if (tracking.size() < 3) return std::nullopt;
  // Leave one out: the camera whose removal leaves the others agreeing best is the suspect.
  // Two views almost always intersect (an error along the epipolar line is invisible), so
  // agreement is also judged by the 3-D head radius each view implies at the triangulated
  // depth: a look-alike further away gives a point at the wrong depth and radii that differ.
  const TrackObservation* suspect = nullptr;
  double best_cost = 1e300, suspect_distance = 0;
  for (const TrackObservation* o : tracking) {
    std::vector<CameraModel> cams;
    std::vector<cv::Point2d> pixels;
    std::vector<const TrackObservation*> used;
    for (const TrackObservation* other : tracking)
      if (other != o) {
        cams.push_back(*camera(other->camera_id));
        pixels.emplace_back(other->x_px, other->y_px);
        used.push_back(other);
      }
    const auto world = triangulate(cams, pixels);
    if (!world) continue;
    double head = 0, rmin = 1e300, rmax = 0;
    bool in_front = true;
    for (std::size_t i = 0; i < cams.size(); ++i) {
      const double z = depth(cams[i], *world);
      in_front = in_front && z > 0;
      const double r = std::max(used[i]->hx_px, used[i]->hy_px);
      head = std::max(head, r);
      rmin = std::min(rmin, r * z / cams[i].K(0, 0));
      rmax = std::max(rmax, r * z / cams[i].K(0, 0));
    }
    const CameraModel& target = *camera(o->camera_id);
    const auto p = target.project(*world);
    if (!in_front || !p || depth(target, *world) <= 0 || rmin <= 0) continue;
    const double rms = reprojectionRms(cams, pixels, *world);
    const double cost = rms / std::max(1.0, head) + std::abs(std::log(rmax / rmin));
    if (cost < best_cost) {
      best_cost = cost;
      suspect = o;
      suspect_distance = std::hypot(p->x - o->x_px, p->y - o->y_px);
    }
  }
  if (!suspect) return std::nullopt;
  const double tolerance = std::max(params_.disagreement_sigmas * params_.line_sigma_px,
                                    2.0 * std::max(suspect->hx_px, suspect->hy_px));
  // The others must agree well (within half a head and 30 % in radius) to overrule it.
  if (best_cost > 0.5 + std::log(1.3) || suspect_distance <= tolerance) return std::nullopt;
  return suspect->camera_id;
}

std::vector<v1::ReinitHint> EpipolarCoordinator::update(
    std::int64_t now_us, const std::vector<TrackObservation>& moment) {
  std::vector<v1::ReinitHint> hints;
  if (!params_.enabled || params_.hint_rate_hz <= 0) return hints;
  const auto period_us = static_cast<std::int64_t>(1e6 / params_.hint_rate_hz);
  const std::optional<std::string> odd =
      params_.disagreement_sigmas > 0 ? outlier(moment) : std::nullopt;
  for (const auto& o : moment) {
    const bool helpless =
        o.status == v1::TRACK_STATUS_SEARCHING || o.status == v1::TRACK_STATUS_LOST;
    if (!helpless && o.camera_id != odd) continue;
    // next_hint_us_ advances by whole periods, so moments arriving at a frame rate that is
    // not a multiple of the hint rate still average hint_rate_hz.
    auto next = next_hint_us_.find(o.camera_id);
    if (next != next_hint_us_.end() && now_us < next->second) continue;
    auto hint = hintFor(o.camera_id, moment);
    if (!hint) continue;
    // A camera sure of a look-alike needs most of its samples moved: with a few, both places
    // score alike (a look-alike's face vs the target's turned head) and E[S] falls between.
    if (!helpless) hint->set_fraction(static_cast<float>(params_.disagreement_fraction));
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

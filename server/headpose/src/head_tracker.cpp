// The stereo face tracking loop (see head_tracker.hpp).
#include "roomcast/headpose/head_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/headpose/acquisition.hpp"

namespace roomcast::headpose {

namespace {

bool finite(const cv::Point2d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

bool finite(const cv::Vec3d& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

cv::Matx33d rodrigues(const cv::Vec3d& w) {
  cv::Matx33d R;
  cv::Rodrigues(w, R);
  return R;
}

cv::Vec3d rotationVector(const cv::Matx33d& R) {
  cv::Vec3d w;
  cv::Rodrigues(R, w);
  return w;
}

// Offset of the parabola's vertex through (-1, a), (0, b), (1, c), in [-0.5, 0.5].
double parabolaPeak(double a, double b, double c) {
  const double d = a - 2 * b + c;
  if (!(d < 0)) return 0;
  return std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
}

bool insideImage(const CameraModel& cam, const cv::Point2d& p, double margin) {
  return finite(p) && p.x >= margin && p.y >= margin && p.x < cam.image_size.width - margin &&
         p.y < cam.image_size.height - margin;
}

}  // namespace

const char* statusName(HeadPoseStatus status) {
  switch (status) {
    case HeadPoseStatus::kNoModel:
      return "no_model";
    case HeadPoseStatus::kTracking:
      return "tracking";
    case HeadPoseStatus::kLost:
      return "lost";
    case HeadPoseStatus::kBadInput:
      return "bad_input";
  }
  return "unknown";
}

HeadPoseTracker::HeadPoseTracker(std::vector<CameraModel> cameras, TrackerParams params)
    : cameras_(std::move(cameras)),
      params_(params),
      texture_(params.texture),
      rays_(cameras_.size()),
      gray_(cameras_.size()) {}

void HeadPoseTracker::setModel(FacialModel model, const RigidTransform& pose) {
  model_ = std::move(model);
  model_.templates.resize(cameras_.size());
  model_.face_templates.resize(cameras_.size());
  model_.textures.resize(cameras_.size());
  model_.texture_jacobians.resize(cameras_.size());
  pose_ = pose;
  velocity_ = {0, 0, 0};
  angular_velocity_ = {0, 0, 0};
  has_model_ = true;
  lost_ = false;
  lost_frames_ = 0;
  refine_sum_ = {};
  refine_count_ = {};
  refine_frames_seen_ = 0;
  texture_.clear();
}

cv::Vec3d HeadPoseTracker::hintedCentre(const cv::Matx33d& R) const {
  return *hint_ - R * model_.params.colour_centre_in_head_m;
}

bool HeadPoseTracker::offHint(const RigidTransform& pose) const {
  const cv::Vec3d& m = params_.max_hint_offset_m;
  if (!hint_ || !(m[0] > 0) || !(m[1] > 0) || !(m[2] > 0)) return false;
  const cv::Vec3d d = pose.R.t() * (pose.t - hintedCentre(pose.R));  // head frame
  double q = 0;
  for (int k = 0; k < 3; ++k) q += (d[k] / m[k]) * (d[k] / m[k]);
  return q > 1;
}

bool HeadPoseTracker::hintPosition(const cv::Vec3d& colour_centre_m) {
  if (!finite(colour_centre_m)) return false;
  hint_ = colour_centre_m;
  return true;
}

int HeadPoseTracker::hintViews(const std::vector<ViewHint>& hints) {
  view_hints_.clear();
  for (const ViewHint& h : hints) {
    if (!finite(h.camera_centre_m)) continue;
    const double rho =
        std::isfinite(h.front_rho) ? h.front_rho : std::numeric_limits<double>::quiet_NaN();
    if (h.view == "front")
      view_hints_.push_back({h.camera_centre_m, 0.0, params_.view_front_max_deg, rho});
    else if (h.view == "side")
      view_hints_.push_back(
          {h.camera_centre_m, params_.view_side_min_deg, params_.view_side_max_deg, rho});
    else if (h.view == "back")
      view_hints_.push_back({h.camera_centre_m, params_.view_back_min_deg, 180.0, rho});
  }
  return static_cast<int>(view_hints_.size());
}

bool HeadPoseTracker::agreesWithViews(const RigidTransform& pose) const {
  std::vector<double> angles;
  for (const ViewRange& v : view_hints_) {
    angles.push_back(faceAngleDeg(pose, v.camera_centre_m));
    if (angles.back() < v.min_deg || angles.back() > v.max_deg) return false;
  }
  // The order of the front rho (NaN compares false: no constraint).
  for (std::size_t a = 0; a < view_hints_.size(); ++a)
    for (std::size_t b = 0; b < view_hints_.size(); ++b)
      if (view_hints_[a].front_rho - view_hints_[b].front_rho > params_.view_front_rho_margin &&
          angles[a] > angles[b] + params_.view_order_tolerance_deg)
        return false;
  return true;
}

cv::Mat HeadPoseTracker::templateFor(int camera, int feature, const RigidTransform& pose) const {
  const auto c = static_cast<std::size_t>(camera);
  const auto i = static_cast<std::size_t>(feature);
  const bool own = model_.hasTemplate(c, feature);
  if (!params_.warp_templates) return own ? model_.templates[c][i] : cv::Mat();
  const auto J = featureJacobian(model_, feature, pose, cameras_[c]);
  if (!J) return own ? model_.templates[c][i] : cv::Mat();
  if (own && c < model_.textures.size() && !model_.textures[c][i].empty()) {
    // Nearly the view it was cut in: the template itself (no resampling blur).
    const cv::Matx22d M = model_.texture_jacobians[c][i] * J->inv();
    const cv::Matx22d D = M - cv::Matx22d::eye();
    if (std::max({std::abs(D(0, 0)), std::abs(D(0, 1)), std::abs(D(1, 0)), std::abs(D(1, 1))}) <
        0.05)
      return model_.templates[c][i];
    return warpedTemplate(model_, c, feature, *J);
  }
  if (own) return model_.templates[c][i];
  if (!params_.share_templates) return {};
  if (!params_.share_into_bare_cameras && !model_.hasTemplates(c)) return {};
  // Another camera's texture: the one cut most frontally (largest tangent-plane scale per
  // pixel of its own camera, relative to the target's).
  std::size_t best = model_.textures.size();
  double best_det = 0;
  for (std::size_t k = 0; k < model_.textures.size(); ++k) {
    if (k == c || model_.textures[k][i].empty()) continue;
    const double d = std::abs(cv::determinant(model_.texture_jacobians[k][i]));
    if (d > best_det) {
      best_det = d;
      best = k;
    }
  }
  if (best == model_.textures.size()) return {};
  return warpedTemplate(model_, best, feature, *J);
}

std::optional<cv::Point2d> HeadPoseTracker::searchFeature(int camera, const cv::Mat& T,
                                                          const cv::Point2d& centre,
                                                          double radius_px, const Line2d* epipolar,
                                                          double& correlation) const {
  correlation = 0;
  const cv::Mat& gray = gray_[static_cast<std::size_t>(camera)];
  if (T.empty() || !finite(centre)) return std::nullopt;
  const int half = T.cols / 2;
  const int r = std::max(1, static_cast<int>(std::lround(radius_px)));
  const int cx = static_cast<int>(std::lround(centre.x)),
            cy = static_cast<int>(std::lround(centre.y));
  const cv::Rect want(cx - r - half, cy - r - half, 2 * (r + half) + 1, 2 * (r + half) + 1);
  const cv::Rect win = want & cv::Rect(0, 0, gray.cols, gray.rows);
  if (win.width < T.cols + 2 || win.height < T.rows + 2) return std::nullopt;
  cv::Mat patch, res;
  gray(win).convertTo(patch, CV_32F);
  cv::matchTemplate(patch, T, res, cv::TM_CCOEFF_NORMED);
  cv::patchNaNs(res, -1.0);  // flat windows: no correlation at all
  const CameraModel& cam = cameras_[static_cast<std::size_t>(camera)];
  if (epipolar) {
    const bool distorted = !cam.distortion.empty();
    for (int y = 0; y < res.rows; ++y)
      for (int x = 0; x < res.cols; ++x) {
        cv::Point2d p(win.x + x + half, win.y + y + half);
        if (distorted) p = cam.undistortPixel(p);
        if (pointLineDistance(*epipolar, p) > params_.epipolar_band_px) res.at<float>(y, x) = -1;
      }
  }
  double max_v = 0;
  cv::Point loc;
  cv::minMaxLoc(res, nullptr, &max_v, nullptr, &loc);
  if (!(max_v > -1)) return std::nullopt;
  double dx = 0, dy = 0;
  if (loc.x > 0 && loc.x + 1 < res.cols)
    dx = parabolaPeak(res.at<float>(loc.y, loc.x - 1), res.at<float>(loc.y, loc.x),
                      res.at<float>(loc.y, loc.x + 1));
  if (loc.y > 0 && loc.y + 1 < res.rows)
    dy = parabolaPeak(res.at<float>(loc.y - 1, loc.x), res.at<float>(loc.y, loc.x),
                      res.at<float>(loc.y + 1, loc.x));
  correlation = std::clamp(max_v, 0.0, 1.0);
  return cv::Point2d(win.x + loc.x + half + dx, win.y + loc.y + half + dy);
}

HeadPoseTracker::Measurement HeadPoseTracker::measure(const RigidTransform& predicted,
                                                      double radius_px) const {
  Measurement m;
  std::vector<FeaturePixels> proj(cameras_.size());
  for (std::size_t c = 0; c < cameras_.size(); ++c)
    proj[c] = projectModel(model_, predicted, cameras_[c]);
  std::vector<cv::Mat> templates(cameras_.size());
  for (int i = 0; i < kFeatureCount; ++i) {
    std::vector<std::pair<double, int>> order;  // (angle, camera)
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
      templates[c].release();
      if (!insideImage(cameras_[c], proj[c][static_cast<std::size_t>(i)], 2)) continue;
      const double a = featureCameraAngleDeg(model_, i, predicted, cameras_[c]);
      if (a > params_.max_feature_angle_deg) continue;
      templates[c] = templateFor(static_cast<int>(c), i, predicted);
      if (!templates[c].empty()) order.emplace_back(a, static_cast<int>(c));
    }
    std::sort(order.begin(), order.end());
    auto& obs = m.obs[static_cast<std::size_t>(i)];
    std::size_t k = 0;
    // The primary view: the most frontal one whose search succeeds.
    for (; k < order.size() && obs.empty(); ++k) {
      const int c = order[k].second;
      double corr = 0;
      const auto p = searchFeature(c, templates[static_cast<std::size_t>(c)],
                                   proj[static_cast<std::size_t>(c)][static_cast<std::size_t>(i)],
                                   radius_px, nullptr, corr);
      if (p && corr >= params_.min_correlation) obs.push_back({c, *p, corr});
    }
    if (obs.empty()) continue;
    // The other views: along the epipolar line of the primary match.
    const Observation primary = obs.front();
    for (; k < order.size(); ++k) {
      const int c = order[k].second;
      const Line2d line = epipolarLine(cameras_[static_cast<std::size_t>(primary.camera)],
                                       cameras_[static_cast<std::size_t>(c)], primary.px);
      double corr = 0;
      const auto p = searchFeature(c, templates[static_cast<std::size_t>(c)],
                                   proj[static_cast<std::size_t>(c)][static_cast<std::size_t>(i)],
                                   radius_px, &line, corr);
      if (p && corr >= params_.min_correlation) obs.push_back({c, *p, corr});
    }
  }
  return m;
}

HeadPoseTracker::Fit HeadPoseTracker::fit(const Measurement& m,
                                          const RigidTransform& predicted) const {
  Fit f;
  f.pose = predicted;
  // Steps 3-4: triangulate the stereo features, weighted Kabsch, one reweighting pass.
  std::vector<cv::Vec3d> model_pts, world_pts;
  std::vector<double> weights;
  for (int i = 0; i < kFeatureCount; ++i) {
    const auto& obs = m.obs[static_cast<std::size_t>(i)];
    f.observations += static_cast<int>(obs.size());
    if (obs.size() < 2) continue;
    std::vector<CameraModel> cams;
    std::vector<cv::Point2d> px;
    std::vector<double> corr;
    for (const auto& o : obs) {
      cams.push_back(cameras_[static_cast<std::size_t>(o.camera)]);
      px.push_back(o.px);
      corr.push_back(o.correlation);
    }
    const auto X = triangulate(cams, px);
    if (!X) continue;
    std::sort(corr.rbegin(), corr.rend());
    model_pts.push_back(model_.points_m[static_cast<std::size_t>(i)]);
    world_pts.push_back(*X);
    f.triangulated[static_cast<std::size_t>(i)] = *X;
    weights.push_back(corr[0] * corr[1]);
    ++f.stereo;
  }
  if (f.stereo >= 3) {
    if (auto k = fitRigid(model_pts, world_pts, weights)) {
      for (std::size_t j = 0; j < weights.size(); ++j) {
        const double d =
            cv::norm(k->apply(model_pts[j]) - world_pts[j]) / params_.outlier_distance_m;
        weights[j] /= 1.0 + d * d;
      }
      if (auto k2 = fitRigid(model_pts, world_pts, weights)) k = k2;
      // A 3-D fit from few noisy points may be worse than the prediction; keep it only when
      // it stays near (the 2-D refinement starts from it).
      if (cv::norm(k->t - predicted.t) < 0.25) f.pose = *k;
    }
  }
  // Step 5: weighted Gauss-Newton on the reprojection errors of all views.
  struct Obs2 {
    int feature, camera;
    cv::Point2d px;
    double w;
  };
  std::vector<Obs2> all;
  for (int i = 0; i < kFeatureCount; ++i)
    for (const auto& o : m.obs[static_cast<std::size_t>(i)])
      all.push_back({i, o.camera, o.px, o.correlation});
  auto residuals = [&](const RigidTransform& pose, std::vector<double>& r,
                       const std::vector<double>& robust) {
    r.clear();
    for (std::size_t j = 0; j < all.size(); ++j) {
      const auto& o = all[j];
      const auto p = cameras_[static_cast<std::size_t>(o.camera)].project(
          pose.apply(model_.points_m[static_cast<std::size_t>(o.feature)]));
      const double s = std::sqrt(o.w * robust[j]) / params_.pixel_sigma_px;
      if (!p) {
        r.push_back(1e3);
        r.push_back(1e3);
        continue;
      }
      r.push_back(s * (p->x - o.px.x));
      r.push_back(s * (p->y - o.px.y));
    }
    const cv::Vec3d dt = (pose.t - predicted.t) * (1.0 / params_.prior_position_m);
    const cv::Vec3d dw =
        rotationVector(pose.R * predicted.R.t()) * (1.0 / (params_.prior_rotation_deg * kDegToRad));
    for (int k = 0; k < 3; ++k) r.push_back(dt[k]);
    for (int k = 0; k < 3; ++k) r.push_back(dw[k]);
    if (hint_) {
      const cv::Vec3d dh = pose.R.t() * (pose.t - hintedCentre(pose.R));  // head frame
      for (int k = 0; k < 3; ++k) r.push_back(dh[k] / params_.hint_sigma_m[k]);
    }
  };
  if (params_.refine_reprojection && all.size() >= 3) {
    std::vector<double> robust(all.size(), 1.0), r0, r1;
    RigidTransform pose = f.pose;
    for (int it = 0; it < 6; ++it) {
      residuals(pose, r0, robust);
      const int n = static_cast<int>(r0.size());
      Eigen::MatrixXd J(n, 6);
      const double eps = 1e-5;
      for (int k = 0; k < 6; ++k) {
        RigidTransform q = pose;
        if (k < 3) {
          cv::Vec3d w(0, 0, 0);
          w[k] = eps;
          q.R = rodrigues(w) * pose.R;
          // rotate about the head centre: t unchanged
        } else {
          q.t[k - 3] += eps;
        }
        residuals(q, r1, robust);
        for (int j = 0; j < n; ++j)
          J(j, k) = (r1[static_cast<std::size_t>(j)] - r0[static_cast<std::size_t>(j)]) / eps;
      }
      Eigen::VectorXd r = Eigen::Map<Eigen::VectorXd>(r0.data(), n);
      Eigen::MatrixXd A = J.transpose() * J;
      A.diagonal().array() += 1e-9 + 1e-6 * A.diagonal().maxCoeff();
      const Eigen::VectorXd delta = A.ldlt().solve(-J.transpose() * r);
      if (!delta.allFinite()) break;
      pose.R = rodrigues({delta[0], delta[1], delta[2]}) * pose.R;
      pose.t += cv::Vec3d(delta[3], delta[4], delta[5]);
      // Huber weights from the new residuals (in pixels).
      for (std::size_t j = 0; j < all.size(); ++j) {
        const auto& o = all[j];
        const auto p = cameras_[static_cast<std::size_t>(o.camera)].project(
            pose.apply(model_.points_m[static_cast<std::size_t>(o.feature)]));
        const double e = p ? cv::norm(*p - o.px) : 1e3;
        const double k = 2.0 * params_.pixel_sigma_px;
        robust[j] = e <= k ? 1.0 : k / e;
      }
      if (delta.norm() < 1e-7) break;
    }
    f.pose = pose;
  }
  // Orthonormalise (numerical drift over many frames).
  {
    cv::Vec3d w = rotationVector(f.pose.R);
    f.pose.R = rodrigues(w);
  }
  // Feature reliabilities: the product of the two best correlations (one view: its
  // correlation counts twice), zero when the fitted model misses the measurement.
  for (int i = 0; i < kFeatureCount; ++i) {
    const auto& obs = m.obs[static_cast<std::size_t>(i)];
    if (obs.empty()) continue;
    std::vector<double> corr;
    double err2 = 0;
    for (const auto& o : obs) {
      corr.push_back(o.correlation);
      const auto p = cameras_[static_cast<std::size_t>(o.camera)].project(
          f.pose.apply(model_.points_m[static_cast<std::size_t>(i)]));
      const double e = p ? cv::norm(*p - o.px) : 1e3;
      err2 += e * e;
    }
    std::sort(corr.rbegin(), corr.rend());
    double r = corr.size() >= 2 ? corr[0] * corr[1] : corr[0] * corr[0];
    if (std::sqrt(err2 / static_cast<double>(obs.size())) > 3.0 * params_.pixel_sigma_px) r = 0;
    f.feature_reliability[static_cast<std::size_t>(i)] = r;
    f.reliability += r / kFeatureCount;
  }
  return f;
}

double HeadPoseTracker::appearanceScore(const RigidTransform& pose, double shift_px,
                                        RigidTransform* shifted) {
  if (texture_.empty()) return -1;
  double sum = 0, wsum = 0;
  std::vector<CameraModel> cams;
  std::vector<cv::Point2d> centres;
  const int s = std::max(0, static_cast<int>(std::ceil(shift_px)));
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const CameraModel& cam = cameras_[c];
    const cv::Rect image(0, 0, gray_[c].cols, gray_[c].rows);
    if (rays_[c].empty()) rays_[c] = pixelRays(cam, image);
    const auto R = texture_.render(cam, pose, &rays_[c]);
    if (!R || R->known < params_.appearance_min_pixels) continue;
    const cv::Rect search(R->box.x - s, R->box.y - s, R->box.width + 2 * s, R->box.height + 2 * s);
    if ((search & image) != search) continue;
    cv::Mat img, res;
    gray_[c](search).convertTo(img, CV_32F);
    cv::matchTemplate(img, R->patch, res, cv::TM_CCOEFF_NORMED, R->mask);
    cv::patchNaNs(res, -1.0);
    double best = 0;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &best, nullptr, &loc);
    if (!(best > -1) || !std::isfinite(best)) continue;
    sum += best * R->known;
    wsum += R->known;
    if (const auto p = cam.project(pose.t)) {
      cams.push_back(cam);
      centres.emplace_back(p->x + loc.x - s, p->y + loc.y - s);
    }
  }
  if (!(wsum > 0)) return -1;
  if (shifted) {
    *shifted = pose;
    if (cams.size() >= 2) {
      if (const auto X = triangulate(cams, centres); X && cv::norm(*X - pose.t) < 0.15)
        shifted->t = *X;
    } else if (cams.size() == 1) {
      // One view: the centre moves across that view's line of sight at its depth.
      const double depth = cv::norm(pose.t - cams[0].centre());
      shifted->t = cams[0].centre() + cams[0].rayDirection(centres[0]) * depth;
    }
  }
  return sum / wsum;
}

std::optional<RigidTransform> HeadPoseTracker::appearanceSearch(
    const std::vector<cv::Vec3d>& centres, double& score) {
  score = -1;
  double last_yaw = 0, last_pitch = 0;
  yawPitchDeg(pose_, last_yaw, last_pitch);
  last_pitch = std::clamp(last_pitch, -20.0, 20.0);
  const double step = std::max(5.0, params_.recovery_yaw_step_deg);
  const int steps = static_cast<int>(std::lround(360.0 / step));
  std::vector<std::pair<double, RigidTransform>> top;  // (score, pose), best first
  for (const cv::Vec3d& centre : centres)
    for (int k = 0; k < steps; ++k) {
      const RigidTransform hyp = uprightPose(last_yaw + k * step, last_pitch, centre);
      bool seen = false;
      for (const auto& cam : cameras_)
        seen = seen || faceCameraAngleDeg(hyp, cam) < params_.max_feature_angle_deg;
      if (!seen || !agreesWithViews(hyp)) continue;
      RigidTransform moved;
      const double sc = appearanceScore(hyp, params_.appearance_shift_px, &moved);
      if (sc < 0) continue;
      top.emplace_back(sc, moved);
      std::sort(top.begin(), top.end(),
                [](const auto& a, const auto& b) { return a.first > b.first; });
      if (top.size() > 3) top.pop_back();
    }
  if (top.empty()) return std::nullopt;
  // Local refinement of the best few: heading and pitch in halving steps, the centre by the
  // 2-D shifts.
  std::optional<RigidTransform> best;
  for (auto [sc, pose] : top) {
    double yaw = 0, pitch = 0;
    yawPitchDeg(pose, yaw, pitch);
    sc = appearanceScore(pose, 3, &pose);
    for (double d : {step / 2, step / 4, step / 8}) {
      bool moved = true;
      for (int it = 0; it < 3 && moved; ++it) {
        moved = false;
        for (const auto& [dy, dp] : {std::pair{d, 0.0}, {-d, 0.0}, {0.0, d}, {0.0, -d}}) {
          const RigidTransform hyp =
              uprightPose(yaw + dy, std::clamp(pitch + dp, -30.0, 30.0), pose.t);
          if (!agreesWithViews(hyp)) continue;
          RigidTransform q;
          const double v = appearanceScore(hyp, 3, &q);
          if (v > sc) {
            sc = v;
            pose = q;
            yaw += dy;
            pitch = std::clamp(pitch + dp, -30.0, 30.0);
            moved = true;
          }
        }
      }
    }
    if (sc > score) {
      score = sc;
      best = pose;
    }
  }
  return best;
}

std::optional<HeadPoseTracker::Fit> HeadPoseTracker::recover() {
  struct Found {
    int camera;
    cv::Point2d px;
    double corr;
  };
  std::vector<Found> found;
  const cv::Vec3d centroid_m = model_.featureCentroid();
  const cv::Vec3d around =
      hint_ ? hintedCentre(pose_.R) + pose_.R * centroid_m : pose_.apply(centroid_m);
  const double s = model_.params.face_template_scale;
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const cv::Mat& F = model_.face_templates[c];
    if (F.empty()) continue;
    const cv::Mat& gray = gray_[c];
    cv::Rect region(0, 0, gray.cols, gray.rows);
    if (const auto p = cameras_[c].project(around); p && insideImage(cameras_[c], *p, 0)) {
      const int r = static_cast<int>(params_.recovery_radius_px) + static_cast<int>(F.cols / s);
      region = cv::Rect(static_cast<int>(p->x) - r, static_cast<int>(p->y) - r, 2 * r, 2 * r) &
               cv::Rect(0, 0, gray.cols, gray.rows);
    }
    cv::Mat low, lowf, res;
    cv::resize(gray(region), low, cv::Size(), s, s, cv::INTER_AREA);
    if (low.cols < F.cols + 2 || low.rows < F.rows + 2) continue;
    low.convertTo(lowf, CV_32F);
    cv::matchTemplate(lowf, F, res, cv::TM_CCOEFF_NORMED);
    cv::patchNaNs(res, -1.0);
    double max_v = 0;
    cv::Point loc;
    cv::minMaxLoc(res, nullptr, &max_v, nullptr, &loc);
    if (max_v < params_.min_face_correlation) continue;
    const cv::Point2d centre((loc.x + F.cols / 2.0) / s + region.x,
                             (loc.y + F.rows / 2.0) / s + region.y);
    found.push_back({static_cast<int>(c), centre, max_v});
  }
  // The best-agreeing pair of face centres.
  cv::Vec3d face(0, 0, 0);
  bool have_face = false;
  double best_rms = params_.max_face_reprojection_px;
  for (std::size_t a = 0; a < found.size(); ++a)
    for (std::size_t b = a + 1; b < found.size(); ++b) {
      const std::vector<CameraModel> cams{cameras_[static_cast<std::size_t>(found[a].camera)],
                                          cameras_[static_cast<std::size_t>(found[b].camera)]};
      const std::vector<cv::Point2d> px{found[a].px, found[b].px};
      const auto X = triangulate(cams, px);
      if (!X) continue;
      const double rms = reprojectionRms(cams, px, *X);
      if (rms <= best_rms) {
        best_rms = rms;
        face = *X;
        have_face = true;
      }
    }
  // Where the head may be: the hinted centre, the head behind the triangulated face, and the
  // last reliable position while the loss is recent (the head has not gone far).
  std::vector<std::pair<cv::Vec3d, bool>> centres;  // (point, is a face centroid)
  if (hint_) centres.emplace_back(hintedCentre(pose_.R), false);
  if (have_face) centres.emplace_back(face, true);
  if (lost_frames_ <= params_.recovery_recent_frames) centres.emplace_back(pose_.t, false);
  if (centres.empty()) return std::nullopt;
  if (params_.use_appearance && !texture_.empty()) {
    std::vector<cv::Vec3d> points;
    for (const auto& [point, is_face] : centres)
      points.push_back(is_face ? point - pose_.R * centroid_m : point);
    double score = -1;
    const auto pose = appearanceSearch(points, score);
    if (!pose || score < params_.appearance_min_score) return std::nullopt;
    // The features from there; their fit is kept when the appearance agrees with it.
    const Fit f1 = fit(measure(*pose, 2 * params_.search_radius_px), *pose);
    const Fit f2 = fit(measure(f1.pose, params_.search_radius_px), f1.pose);
    int features = 0;
    for (const auto& r : f2.feature_reliability) features += r > 0;

    // The appearance vouches for the heading, so the features need only the tracking
    // threshold here (not recovery_min_reliability, which guards the feature-only search).
    if (features >= params_.appearance_min_features &&
        f2.reliability >= params_.reliability_threshold &&
        appearanceScore(f2.pose, 1) >= params_.appearance_min_score)
      return f2;
    return std::nullopt;
  }
  // Without the appearance (the seed's way): the last orientation turned about the vertical
  // in 30 degree steps, at the triangulated face or the hinted centre.
  if (!have_face && !hint_) return std::nullopt;
  std::optional<Fit> best;
  for (int k : {0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6}) {
    RigidTransform pose;
    pose.R = rodrigues({0, 0, k * 30.0 * kDegToRad}) * pose_.R;
    pose.t = have_face ? face - pose.R * centroid_m : hintedCentre(pose.R);
    if (!agreesWithViews(pose)) continue;
    const Measurement m = measure(pose, 2 * params_.search_radius_px);
    int features = 0;
    for (const auto& o : m.obs) features += !o.empty();
    if (features < params_.min_recovery_features) continue;
    const Fit f = fit(m, pose);
    if (!best || f.reliability > best->reliability) best = f;
  }
  if (!best ||
      best->reliability < std::max(params_.reliability_threshold, params_.recovery_min_reliability))
    return std::nullopt;
  return best;
}

void HeadPoseTracker::refreshTemplates(const RigidTransform& pose) {
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    // A camera without templates gets them whole; the others follow slowly, if at all.
    const double alpha = model_.hasTemplates(c) ? params_.template_refresh_alpha : 1.0;
    if (alpha > 0)
      updateTemplates(model_, c, cameras_[c], gray_[c], pose, alpha, params_.max_feature_angle_deg);
    if (params_.use_appearance)
      texture_.learn(gray_[c], cameras_[c], pose,
                     texture_.empty() ? 1.0 : params_.appearance_learn_alpha);
  }
}

void HeadPoseTracker::refineModel(const Fit& f) {
  if (!params_.refine_model_from_stereo || f.stereo < params_.refine_min_stereo) return;
  // Each triangulated feature in the fitted head frame: where the model should have it.
  const RigidTransform& pose = f.pose;
  for (int i = 0; i < kFeatureCount; ++i)
    if (const auto& X = f.triangulated[static_cast<std::size_t>(i)]) {
      refine_sum_[static_cast<std::size_t>(i)] += pose.R.t() * (*X - pose.t);
      ++refine_count_[static_cast<std::size_t>(i)];
    }
  if (++refine_frames_seen_ < params_.refine_frames) return;
  // A feature triangulated in a third of the frames takes its mean; the others (a far eye
  // corner that one camera never sees) keep the model's point and follow the frame.
  FeaturePoints mean = model_.points_m;
  std::array<bool, kFeatureCount> measured{};
  for (int i = 0; i < kFeatureCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    measured[k] = 3 * refine_count_[k] >= params_.refine_frames;
    if (measured[k]) mean[k] = refine_sum_[k] * (1.0 / refine_count_[k]);
  }
  refine_sum_ = {};
  refine_count_ = {};
  refine_frames_seen_ = 0;
  // `mean` is in the current head frame; the frame it defines maps new head -> old head.
  FeaturePoints points{};
  const auto frame = headFrameFromPoints(mean, measured, model_.params, points);
  if (!frame) return;
  // A re-derivation that moves the head frame a lot is not a refinement: the averaged points
  // are wrong (features on the wrong corners), not the model.
  if (cv::norm(frame->t) > 0.05 || cv::norm(rotationVector(frame->R)) > 25 * kDegToRad) return;
  model_.points_m = points;
  model_.normals = outwardNormals(points);
  pose_.t = pose_.R * frame->t + pose_.t;
  pose_.R = pose_.R * frame->R;
  ++refinements_;
}

HeadPoseResult HeadPoseTracker::makeResult(const Fit& f, HeadPoseStatus status) const {
  HeadPoseResult r;
  r.status = status;
  r.reliable = status == HeadPoseStatus::kTracking;
  r.reliability = f.reliability;
  r.pose = f.pose;
  r.position_m = f.pose.t;
  r.forward = cv::Vec3d(f.pose.R(0, 1), f.pose.R(1, 1), f.pose.R(2, 1));
  yawPitchDeg(f.pose, r.yaw_deg, r.pitch_deg);
  r.feature_reliability = f.feature_reliability;
  r.stereo_features = f.stereo;
  r.observations = f.observations;
  for (const auto& cam : cameras_) {
    r.face_angle_deg.push_back(faceCameraAngleDeg(f.pose, cam));
    r.projected_px.push_back(projectModel(model_, f.pose, cam));
  }
  return r;
}

HeadPoseResult HeadPoseTracker::probe(const RigidTransform& pose, double radius_px) const {
  if (!has_model_ || gray_.empty() || gray_.front().empty()) return {};
  const Fit f = fit(measure(pose, radius_px), pose);
  return makeResult(f, f.reliability >= params_.reliability_threshold ? HeadPoseStatus::kTracking
                                                                      : HeadPoseStatus::kLost);
}

HeadPoseResult HeadPoseTracker::track(const std::vector<cv::Mat>& frames) {
  HeadPoseResult bad;
  bad.status = HeadPoseStatus::kBadInput;
  if (frames.size() != cameras_.size()) {
    bad.error = fmt::format("{} frames for {} cameras", frames.size(), cameras_.size());
    return bad;
  }
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const cv::Mat& f = frames[c];
    if (f.empty() || (f.type() != CV_8UC3 && f.type() != CV_8UC1)) {
      bad.error = fmt::format("frame of camera {} is empty or not 8-bit BGR/grey", cameras_[c].id);
      return bad;
    }
    if (f.size() != cameras_[c].image_size) {
      bad.error =
          fmt::format("frame of camera {} is {}x{}, calibrated for {}x{}", cameras_[c].id, f.cols,
                      f.rows, cameras_[c].image_size.width, cameras_[c].image_size.height);
      return bad;
    }
  }
  if (!has_model_) {
    HeadPoseResult r;
    r.status = HeadPoseStatus::kNoModel;
    return r;
  }
  for (std::size_t c = 0; c < frames.size(); ++c) {
    if (frames[c].type() == CV_8UC1)
      frames[c].copyTo(gray_[c]);
    else
      cv::cvtColor(frames[c], gray_[c], cv::COLOR_BGR2GRAY);
  }
  Fit last;
  last.pose = pose_;
  std::string why;  // why the pose is not reliable
  if (!lost_) {
    RigidTransform predicted = pose_;
    predicted.t += velocity_;
    predicted.R = rodrigues(angular_velocity_) * pose_.R;  // head turns keep turning
    const Fit f = fit(measure(predicted, params_.search_radius_px), predicted);
    double appearance = -1;
    if (params_.use_appearance && f.reliability >= params_.reliability_threshold)
      appearance = appearanceScore(f.pose, 1);
    const bool off_hint = offHint(f.pose);
    if (f.reliability < params_.reliability_threshold)
      why = "low reliability";
    else if (off_hint)
      why = "off the colour trackers' head centre";
    else if (!agreesWithViews(f.pose))
      why = "against the colour trackers' views";
    else if (appearance >= 0 && appearance < params_.appearance_lost_score)
      why = "appearance does not match";
    if (why.empty()) {
      velocity_ = 0.6 * (f.pose.t - pose_.t) + 0.4 * velocity_;
      angular_velocity_ = 0.6 * rotationVector(f.pose.R * pose_.R.t()) + 0.4 * angular_velocity_;
      pose_ = f.pose;
      hint_.reset();
      view_hints_.clear();
      lost_frames_ = 0;
      if (f.reliability >= params_.refresh_min_reliability) refreshTemplates(pose_);
      if (f.reliability >= params_.refine_min_reliability) refineModel(f);
      Fit reported = f;
      reported.pose = pose_;  // after a refinement, the pose in the refined head frame
      HeadPoseResult out = makeResult(reported, HeadPoseStatus::kTracking);
      out.appearance = appearance;
      return out;
    }
    last = f;
    last.pose = pose_;  // the last reliable pose stays the reference for recovery
    lost_ = true;
    velocity_ = {0, 0, 0};
    angular_velocity_ = {0, 0, 0};
  }
  ++lost_frames_;
  auto r = recover();
  if (!r && why.empty()) why = "not recovered";
  if (r && offHint(r->pose)) {
    r.reset();  // the colour trackers' centre contradicts it, as in tracking
    if (why.empty()) why = "recovered off the colour trackers' head centre";
  }
  if (r && !agreesWithViews(r->pose)) {
    r.reset();  // so do their views
    if (why.empty()) why = "recovered against the colour trackers' views";
  }
  if (r) {
    lost_ = false;
    lost_frames_ = 0;
    ++recoveries_;
    pose_ = r->pose;
    hint_.reset();
    view_hints_.clear();
    HeadPoseResult out = makeResult(*r, HeadPoseStatus::kTracking);
    out.recovered = true;
    return out;
  }
  hint_.reset();
  view_hints_.clear();
  HeadPoseResult out = makeResult(last, HeadPoseStatus::kLost);
  out.reliability = last.reliability;
  out.why_lost = why;
  return out;
}

}  // namespace roomcast::headpose

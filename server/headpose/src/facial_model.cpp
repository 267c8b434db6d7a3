// Facial model geometry and template cutting (see facial_model.hpp).
#include "roomcast/headpose/facial_model.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::headpose {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

bool finite(const cv::Vec3d& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

bool finite(const cv::Point2d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

double angleDeg(const cv::Vec3d& a, const cv::Vec3d& b) {
  const double na = cv::norm(a), nb = cv::norm(b);
  if (!(na > 0) || !(nb > 0)) return 180.0;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) * kRadToDeg;
}

}  // namespace

const char* featureName(int feature) {
  static const char* names[] = {"left_eye_outer",  "left_eye_inner", "right_eye_inner",
                                "right_eye_outer", "mouth_left",     "mouth_right"};
  return feature >= 0 && feature < kFeatureCount ? names[feature] : "unknown";
}

cv::Vec3d FacialModel::featureCentroid() const {
  cv::Vec3d c(0, 0, 0);
  for (const auto& p : points_m) c += p;
  return c * (1.0 / kFeatureCount);
}

std::optional<RigidTransform> headFrameFromPoints(const FeaturePoints& p, const ModelParams& params,
                                                  FeaturePoints& model_points) {
  std::array<bool, kFeatureCount> all;
  all.fill(true);
  return headFrameFromPoints(p, all, params, model_points);
}

std::optional<RigidTransform> headFrameFromPoints(const FeaturePoints& p,
                                                  const std::array<bool, kFeatureCount>& measured,
                                                  const ModelParams& params,
                                                  FeaturePoints& model_points) {
  for (const auto& v : p)
    if (!finite(v)) return std::nullopt;
  // The left-right pairs whose two corners are measured: right from their differences, up
  // from the eye pairs' midpoint towards the mouth's.
  const std::array<std::array<int, 2>, 2> eye_pairs_lr{
      {{kLeftEyeOuter, kRightEyeOuter}, {kLeftEyeInner, kRightEyeInner}}};
  cv::Vec3d eye_span(0, 0, 0), eyes(0, 0, 0);
  int eye_pairs = 0;
  for (const auto& [l, r] : eye_pairs_lr) {
    if (!measured[static_cast<std::size_t>(l)] || !measured[static_cast<std::size_t>(r)]) continue;
    eye_span += p[r] - p[l];
    eyes += (p[l] + p[r]) * 0.5;
    ++eye_pairs;
  }
  const bool mouth = measured[kMouthLeft] && measured[kMouthRight];
  if (eye_pairs > 0) {
    eye_span *= 1.0 / eye_pairs;  // the right eye's centre minus the left's
    if (cv::norm(eye_span) < 0.01) return std::nullopt;
  }
  cv::Vec3d right = eye_span + (mouth ? p[kMouthRight] - p[kMouthLeft] : cv::Vec3d(0, 0, 0));
  if (cv::norm(right) < 1e-6) return std::nullopt;
  right = cv::normalize(right);
  // Up from the eyes' and the mouth's midpoints; without both, the input frame's z.
  cv::Vec3d up(0, 0, 1);
  const bool from_features = eye_pairs > 0 && mouth;
  if (from_features) up = eyes * (1.0 / eye_pairs) - (p[kMouthLeft] + p[kMouthRight]) * 0.5;
  up -= right * up.dot(right);
  if (cv::norm(up) < 0.01) return std::nullopt;
  up = cv::normalize(up);
  if (from_features) {  // the mouth-to-eyes direction leans forward of the head's up
    const double a = params.eye_line_tilt_deg * kDegToRad;
    up = std::cos(a) * up - std::sin(a) * up.cross(right);
  }
  const cv::Vec3d forward = up.cross(right);
  cv::Vec3d centroid(0, 0, 0);
  for (const auto& v : p) centroid += v;
  centroid *= 1.0 / kFeatureCount;
  RigidTransform pose = poseFromAxes(right, forward, up, centroid);
  pose.t = centroid + pose.R * params.head_centre_in_face_m;
  for (int i = 0; i < kFeatureCount; ++i) model_points[i] = pose.R.t() * (p[i] - pose.t);
  return pose;
}

FeaturePoints outwardNormals(const FeaturePoints& model_points) {
  FeaturePoints normals;
  for (int i = 0; i < kFeatureCount; ++i) {
    const double n = cv::norm(model_points[i]);
    normals[i] = n > 0 ? model_points[i] * (1.0 / n) : cv::Vec3d(0, 1, 0);
  }
  return normals;
}

FacialModel makeModel(const FeaturePoints& model_points, std::size_t cameras,
                      const ModelParams& params) {
  FacialModel m;
  m.points_m = model_points;
  m.normals = outwardNormals(model_points);
  m.templates.resize(cameras);
  m.face_templates.resize(cameras);
  m.textures.resize(cameras);
  m.texture_jacobians.resize(cameras);
  m.params = params;
  m.template_px = params.min_template_px | 1;
  return m;
}

FeaturePixels projectModel(const FacialModel& model, const RigidTransform& pose,
                           const CameraModel& camera) {
  FeaturePixels out;
  for (int i = 0; i < kFeatureCount; ++i) {
    const auto px = camera.project(pose.apply(model.points_m[i]));
    out[i] = px ? *px : cv::Point2d(std::nan(""), std::nan(""));
  }
  return out;
}

double faceAngleDeg(const RigidTransform& pose, const cv::Vec3d& point_m) {
  const cv::Vec3d forward(pose.R(0, 1), pose.R(1, 1), pose.R(2, 1));
  return angleDeg(forward, point_m - pose.t);
}

double faceCameraAngleDeg(const RigidTransform& pose, const CameraModel& camera) {
  return faceAngleDeg(pose, camera.centre());
}

double featureCameraAngleDeg(const FacialModel& model, int feature, const RigidTransform& pose,
                             const CameraModel& camera) {
  const cv::Vec3d normal = pose.R * model.normals[static_cast<std::size_t>(feature)];
  const cv::Vec3d point = pose.apply(model.points_m[static_cast<std::size_t>(feature)]);
  return angleDeg(normal, camera.centre() - point);
}

std::optional<cv::Matx22d> featureJacobian(const FacialModel& model, int feature,
                                           const RigidTransform& pose, const CameraModel& camera) {
  const auto i = static_cast<std::size_t>(feature);
  const cv::Vec3d n = pose.R * model.normals[i];
  const cv::Vec3d right(pose.R(0, 0), pose.R(1, 0), pose.R(2, 0));
  cv::Vec3d u = right - n * right.dot(n);
  if (cv::norm(u) < 1e-6) return std::nullopt;
  u = cv::normalize(u);
  const cv::Vec3d v = n.cross(u);  // "up" on the plane (head right x forward-ish)
  const cv::Vec3d X = pose.apply(model.points_m[i]);
  constexpr double eps = 0.005;  // 5 mm: well inside the linear range of the projection
  const auto p0 = camera.project(X), pu = camera.project(X + u * eps),
             pv = camera.project(X + v * eps);
  if (!p0 || !pu || !pv) return std::nullopt;
  const cv::Matx22d J((pu->x - p0->x) / eps, (pv->x - p0->x) / eps, (pu->y - p0->y) / eps,
                      (pv->y - p0->y) / eps);
  if (!(std::abs(cv::determinant(J)) > 1e-3)) return std::nullopt;
  return J;
}

namespace {

// dst(x) = src(M (x - c_dst) + c_src): src's pixels mapped by M^-1 into dst's frame.
cv::Mat warpAbout(const cv::Mat& src, const cv::Matx22d& M, cv::Size dst_size) {
  const cv::Point2d cs((src.cols - 1) / 2.0, (src.rows - 1) / 2.0);
  const cv::Point2d cd((dst_size.width - 1) / 2.0, (dst_size.height - 1) / 2.0);
  const cv::Matx23d A(M(0, 0), M(0, 1), cs.x - M(0, 0) * cd.x - M(0, 1) * cd.y, M(1, 0), M(1, 1),
                      cs.y - M(1, 0) * cd.x - M(1, 1) * cd.y);
  cv::Mat dst;
  cv::warpAffine(src, dst, A, dst_size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return dst;
}

}  // namespace

cv::Mat warpedTemplate(const FacialModel& model, std::size_t source_camera, int feature,
                       const cv::Matx22d& target) {
  const auto i = static_cast<std::size_t>(feature);
  if (source_camera >= model.textures.size() || model.textures[source_camera][i].empty()) return {};
  const cv::Mat& tex = model.textures[source_camera][i];
  const cv::Matx22d& J = model.texture_jacobians[source_camera][i];
  // Target pixel offset d -> plane offset target^-1 d -> texture pixel offset J target^-1 d.
  const cv::Matx22d M = J * target.inv();
  // The template's corners must land inside the texture (which is twice its side).
  const double half_t = (model.template_px - 1) / 2.0, half_x = (tex.cols - 1) / 2.0;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1}) {
      const cv::Vec2d c = M * cv::Vec2d(sx * half_t, sy * half_t);
      if (std::abs(c[0]) > half_x || std::abs(c[1]) > half_x) return {};
    }
  return warpAbout(tex, M, {model.template_px, model.template_px});
}

int updateTemplates(FacialModel& model, std::size_t camera_index, const CameraModel& camera,
                    const cv::Mat& gray, const RigidTransform& pose, double alpha,
                    double max_angle_deg) {
  if (gray.empty() || gray.type() != CV_8UC1 || camera_index >= model.templates.size() ||
      !(alpha > 0))
    return 0;
  const FeaturePixels px = projectModel(model, pose, camera);
  const double eye_px = finite(px[kLeftEyeOuter]) && finite(px[kRightEyeOuter])
                            ? cv::norm(px[kLeftEyeOuter] - px[kRightEyeOuter])
                            : 0.0;
  bool any = false;
  for (const auto& cam : model.templates)
    for (const auto& t : cam) any = any || !t.empty();
  if (!any && eye_px > 0) {
    int side = static_cast<int>(std::lround(model.params.template_eye_fraction * eye_px));
    side = std::clamp(side, model.params.min_template_px, model.params.max_template_px);
    model.template_px = side | 1;
  }
  const int half = model.template_px / 2;
  const cv::Rect inside(half + 1, half + 1, gray.cols - 2 * half - 2, gray.rows - 2 * half - 2);
  int written = 0;
  for (int i = 0; i < kFeatureCount; ++i) {
    if (!finite(px[i]) ||
        !inside.contains(cv::Point(static_cast<int>(px[i].x), static_cast<int>(px[i].y))))
      continue;
    if (featureCameraAngleDeg(model, i, pose, camera) > max_angle_deg) continue;
    cv::Mat patch;
    cv::getRectSubPix(gray, {model.template_px, model.template_px},
                      cv::Point2f(static_cast<float>(px[i].x), static_cast<float>(px[i].y)), patch,
                      CV_32F);
    cv::Mat& t = model.templates[camera_index][static_cast<std::size_t>(i)];
    if (t.empty() || t.size() != patch.size() || alpha >= 1.0)
      t = patch;
    else
      cv::addWeighted(t, 1.0 - alpha, patch, alpha, 0.0, t);
    ++written;
    // The texture (twice the side) in its own view geometry: blended in the geometry of the
    // more frontal of the stored and the current view, so it never loses resolution.
    if (model.textures.size() < model.templates.size()) {
      model.textures.resize(model.templates.size());
      model.texture_jacobians.resize(model.templates.size());
    }
    const auto J = featureJacobian(model, i, pose, camera);
    if (!J) continue;
    const int tex_side = 2 * model.template_px + 1;
    cv::Mat big;
    cv::getRectSubPix(gray, {tex_side, tex_side},
                      cv::Point2f(static_cast<float>(px[i].x), static_cast<float>(px[i].y)), big,
                      CV_32F);
    cv::Mat& tex = model.textures[camera_index][static_cast<std::size_t>(i)];
    cv::Matx22d& Jt = model.texture_jacobians[camera_index][static_cast<std::size_t>(i)];
    if (tex.empty() || tex.size() != big.size() || alpha >= 1.0) {
      tex = big;
      Jt = *J;
    } else if (std::abs(cv::determinant(*J)) > 1.2 * std::abs(cv::determinant(Jt))) {
      // The current view is more frontal: the stored texture moves to its geometry.
      const cv::Mat old = warpAbout(tex, Jt * J->inv(), big.size());
      cv::addWeighted(old, 1.0 - alpha, big, alpha, 0.0, tex);
      Jt = *J;
    } else {
      const cv::Mat now = warpAbout(big, *J * Jt.inv(), big.size());
      cv::addWeighted(tex, 1.0 - alpha, now, alpha, 0.0, tex);
    }
  }
  // The whole-face template (low resolution) around the projected centroid.
  const auto centre = camera.project(pose.apply(model.featureCentroid()));
  if (centre && eye_px > 0 && faceCameraAngleDeg(pose, camera) <= max_angle_deg) {
    const int side =
        std::max(8, static_cast<int>(std::lround(model.params.face_template_eye_spans * eye_px)));
    const cv::Rect box(static_cast<int>(std::lround(centre->x)) - side / 2,
                       static_cast<int>(std::lround(centre->y)) - side / 2, side, side);
    if ((box & cv::Rect(0, 0, gray.cols, gray.rows)) == box) {
      cv::Mat full, low;
      gray(box).convertTo(full, CV_32F);
      const double s = model.params.face_template_scale;
      cv::resize(full, low, cv::Size(), s, s, cv::INTER_AREA);
      cv::Mat& f = model.face_templates[camera_index];
      if (f.empty() || f.size() != low.size() || alpha >= 1.0)
        f = low;
      else
        cv::addWeighted(f, 1.0 - alpha, low, alpha, 0.0, f);
    }
  }
  return written;
}

void yawPitchDeg(const RigidTransform& pose, double& yaw_deg, double& pitch_deg) {
  const cv::Vec3d f(pose.R(0, 1), pose.R(1, 1), pose.R(2, 1));
  yaw_deg = std::atan2(f[1], f[0]) * kRadToDeg;
  pitch_deg = std::asin(std::clamp(f[2], -1.0, 1.0)) * kRadToDeg;
}

RigidTransform poseFromAxes(const cv::Vec3d& right, const cv::Vec3d& forward, const cv::Vec3d& up,
                            const cv::Vec3d& t) {
  RigidTransform pose;
  for (int r = 0; r < 3; ++r) {
    pose.R(r, 0) = right[r];
    pose.R(r, 1) = forward[r];
    pose.R(r, 2) = up[r];
  }
  pose.t = t;
  return pose;
}

RigidTransform uprightPose(double yaw_deg, double pitch_deg, const cv::Vec3d& t) {
  const double yaw = yaw_deg * kDegToRad, pitch = pitch_deg * kDegToRad;
  const cv::Vec3d f(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                    std::sin(pitch));
  const cv::Vec3d r = cv::normalize(f.cross(cv::Vec3d(0, 0, 1))), u = r.cross(f);
  return poseFromAxes(r, f, u, t);
}

}  // namespace roomcast::headpose

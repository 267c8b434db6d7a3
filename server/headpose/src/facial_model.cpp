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
  for (const auto& v : p)
    if (!finite(v)) return std::nullopt;
  const cv::Vec3d eyes_left = (p[kLeftEyeOuter] + p[kLeftEyeInner]) * 0.5;
  const cv::Vec3d eyes_right = (p[kRightEyeOuter] + p[kRightEyeInner]) * 0.5;
  if (cv::norm(eyes_right - eyes_left) < 0.01) return std::nullopt;
  cv::Vec3d right = (eyes_right - eyes_left) + (p[kMouthRight] - p[kMouthLeft]);
  if (cv::norm(right) < 1e-6) return std::nullopt;
  right = cv::normalize(right);
  const cv::Vec3d eyes = (eyes_left + eyes_right) * 0.5;
  const cv::Vec3d mouth = (p[kMouthLeft] + p[kMouthRight]) * 0.5;
  cv::Vec3d up = eyes - mouth;
  up -= right * up.dot(right);
  if (cv::norm(up) < 0.01) return std::nullopt;
  up = cv::normalize(up);
  const cv::Vec3d forward = up.cross(right);
  RigidTransform pose;
  for (int r = 0; r < 3; ++r) {
    pose.R(r, 0) = right[r];
    pose.R(r, 1) = forward[r];
    pose.R(r, 2) = up[r];
  }
  cv::Vec3d centroid(0, 0, 0);
  for (const auto& v : p) centroid += v;
  centroid *= 1.0 / kFeatureCount;
  pose.t = centroid + pose.R * params.head_centre_in_face_m;
  for (int i = 0; i < kFeatureCount; ++i) model_points[i] = pose.R.t() * (p[i] - pose.t);
  return pose;
}

FacialModel makeModel(const FeaturePoints& model_points, std::size_t cameras,
                      const ModelParams& params) {
  FacialModel m;
  m.points_m = model_points;
  for (int i = 0; i < kFeatureCount; ++i) {
    const double n = cv::norm(model_points[i]);
    m.normals[i] = n > 0 ? model_points[i] * (1.0 / n) : cv::Vec3d(0, 1, 0);
  }
  m.templates.resize(cameras);
  m.face_templates.resize(cameras);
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

double faceCameraAngleDeg(const RigidTransform& pose, const CameraModel& camera) {
  const cv::Vec3d forward(pose.R(0, 1), pose.R(1, 1), pose.R(2, 1));
  return angleDeg(forward, camera.centre() - pose.t);
}

double featureCameraAngleDeg(const FacialModel& model, int feature, const RigidTransform& pose,
                             const CameraModel& camera) {
  const cv::Vec3d normal = pose.R * model.normals[static_cast<std::size_t>(feature)];
  const cv::Vec3d point = pose.apply(model.points_m[static_cast<std::size_t>(feature)]);
  return angleDeg(normal, camera.centre() - point);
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

}  // namespace roomcast::headpose

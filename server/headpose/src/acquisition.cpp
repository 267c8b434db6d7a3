// Facial model acquisition (see acquisition.hpp).
#include "roomcast/headpose/acquisition.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace roomcast::headpose {

namespace {

constexpr int kWork = 64;  // the face box is resampled to kWork x kWork for the cues

bool finite(const cv::Point2d& p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

// The darkest blob of `band` (a region of the resampled face), its leftmost and rightmost
// points in resampled-face pixels. Pixels below the `fraction` quantile count as dark; the
// blob closest to `expect` (weighted by area) wins. With `eye_below` (an eye band): blobs
// that reach the band's top or sides do not count, and how far below the winner's centroid
// the eye lies when the winner is the eyebrow (0 when not seen).
std::optional<std::pair<cv::Point2d, cv::Point2d>> darkBlobEnds(const cv::Mat& face,
                                                                const cv::Rect& band,
                                                                double fraction, cv::Point2d expect,
                                                                double* eye_below = nullptr) {
  const cv::Mat roi = face(band);
  std::vector<uchar> values(roi.begin<uchar>(), roi.end<uchar>());
  if (values.size() < 16) return std::nullopt;
  const auto k = static_cast<std::size_t>(fraction * static_cast<double>(values.size()));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  const uchar level = values[k];
  cv::Mat dark = roi <= level;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  double best_score = -1;
  for (int l = 1; l < n; ++l) {
    const int area = stats.at<int>(l, cv::CC_STAT_AREA);
    if (area < 3) continue;
    // In an eye band, a blob that reaches its top or either side is hair (the temple, the
    // fringe) or the nose's shadow, not an eye or a brow.
    if (eye_below) {
      const int left = stats.at<int>(l, cv::CC_STAT_LEFT);
      if (left == 0 || left + stats.at<int>(l, cv::CC_STAT_WIDTH) == band.width ||
          stats.at<int>(l, cv::CC_STAT_TOP) == 0)
        continue;
    }
    const cv::Point2d c(centroids.at<double>(l, 0) + band.x, centroids.at<double>(l, 1) + band.y);
    const double d = cv::norm(c - expect) / kWork;
    const double score = area * std::exp(-d * d / (2 * 0.12 * 0.12));
    if (score > best_score) {
      best_score = score;
      best = l;
    }
  }
  if (best < 0) return std::nullopt;
  // The ends: the mean row of the leftmost and of the rightmost column of the blob.
  const int x0 = stats.at<int>(best, cv::CC_STAT_LEFT);
  const int x1 = x0 + stats.at<int>(best, cv::CC_STAT_WIDTH) - 1;
  auto endAt = [&](int x) {
    double sy = 0;
    int count = 0;
    for (int y = 0; y < labels.rows; ++y)
      if (labels.at<int>(y, x) == best) {
        sy += y;
        ++count;
      }
    return cv::Point2d(x + band.x, (count ? sy / count : 0) + band.y);
  };
  auto ends = std::pair{endAt(x0), endAt(x1)};
  if (!eye_below) return ends;
  // An eyebrow over the eye: the darkest, widest blob of an eye band is often the brow, and
  // the eye is a dark blob below it, within its columns and no wider (the eye's dark part at a
  // classroom's 15-20 px faces is its iris), at most 0.16 of the face lower: the nearest
  // such blob.
  *eye_below = 0;
  const double by = centroids.at<double>(best, 1);
  double drop = 0.16 * kWork;
  for (int l = 1; l < n; ++l) {
    if (l == best || stats.at<int>(l, cv::CC_STAT_AREA) < 3) continue;
    const double cx = centroids.at<double>(l, 0), d = centroids.at<double>(l, 1) - by;
    if (cx < x0 || cx > x1 || stats.at<int>(l, cv::CC_STAT_TOP) <= by || d > drop ||
        stats.at<int>(l, cv::CC_STAT_WIDTH) > stats.at<int>(best, cv::CC_STAT_WIDTH))
      continue;
    drop = d;
    *eye_below = d;
  }
  return ends;
}

}  // namespace

cv::Mat toGray(const cv::Mat& frame) {
  if (frame.empty()) return {};
  if (frame.type() == CV_8UC1) return frame;
  if (frame.type() != CV_8UC3) return {};
  cv::Mat g;
  cv::cvtColor(frame, g, cv::COLOR_BGR2GRAY);
  return g;
}

std::optional<FaceFeatures> findFaceFeatures(const cv::Mat& gray, const cv::Rect& face_in) {
  if (gray.empty() || gray.type() != CV_8UC1) return std::nullopt;
  const cv::Rect face = face_in & cv::Rect(0, 0, gray.cols, gray.rows);
  if (face.width < 12 || face.height < 12 || face != face_in) return std::nullopt;
  cv::Mat f;
  cv::resize(gray(face), f, {kWork, kWork}, 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(f, f, {3, 3}, 0.8);
  const auto W = [](double v) { return static_cast<int>(std::lround(v * kWork)); };
  // Image-left eye is the person's right eye (the face looks at the camera).
  const cv::Rect band_l(W(0.08), W(0.24), W(0.42), W(0.32));
  const cv::Rect band_r(W(0.50), W(0.24), W(0.42), W(0.32));
  const cv::Rect band_m(W(0.20), W(0.62), W(0.60), W(0.30));
  double below_l = 0, below_r = 0;
  const auto eye_l = darkBlobEnds(f, band_l, 0.15, cv::Point2d(W(0.30), W(0.42)), &below_l);
  const auto eye_r = darkBlobEnds(f, band_r, 0.15, cv::Point2d(W(0.70), W(0.42)), &below_r);
  const auto mouth = darkBlobEnds(f, band_m, 0.12, cv::Point2d(W(0.50), W(0.76)));
  if (!eye_l || !eye_r || !mouth) return std::nullopt;
  const double eye_span = eye_r->second.x - eye_l->first.x;
  const double eye_y = (eye_l->first.y + eye_r->second.y) / 2;
  const double mouth_y = (mouth->first.y + mouth->second.y) / 2;
  if (eye_span < 0.3 * kWork || mouth->second.x - mouth->first.x < 0.12 * kWork ||
      mouth_y - eye_y < 0.15 * kWork)
    return std::nullopt;
  // A frontal, upright face: the eyes level, the mouth centred below them. Blobs that break
  // this are an eyebrow or a shadow taken for an eye.
  const double eye_mid_x = (eye_l->first.x + eye_r->second.x) / 2;
  const double mouth_mid_x = (mouth->first.x + mouth->second.x) / 2;
  // And the eyes about as wide: the upright cascade fires within some 20 degrees of frontal,
  // where the eyes (about 23 degrees either side of the face's centre line on the head) are
  // foreshortened by cos 43 / cos 3 = 0.73 at most. A narrower one is a blob that merged
  // with the hairline or broke up. See server/headpose/README.md (18).
  const double width_l = eye_l->second.x - eye_l->first.x;
  const double width_r = eye_r->second.x - eye_r->first.x;
  if (std::abs(eye_l->first.y - eye_r->second.y) > 0.08 * eye_span ||
      std::abs(mouth_mid_x - eye_mid_x) > 0.12 * eye_span ||
      std::min(width_l, width_r) < 0.7 * std::max(width_l, width_r))
    return std::nullopt;
  auto back = [&](const cv::Point2d& p) {
    return cv::Point2d(face.x + (p.x + 0.5) * face.width / kWork - 0.5,
                       face.y + (p.y + 0.5) * face.height / kWork - 0.5);
  };
  FaceFeatures out;
  out.px[kRightEyeOuter] = back(eye_l->first);
  out.px[kRightEyeInner] = back(eye_l->second);
  out.px[kLeftEyeInner] = back(eye_r->first);
  out.px[kLeftEyeOuter] = back(eye_r->second);
  out.px[kMouthRight] = back(mouth->first);
  out.px[kMouthLeft] = back(mouth->second);
  // The brows of an upright face are level: one eye's brow stands for both when the other
  // eye's blob was the eye itself, or merged with its brow.
  const int brows = (below_l > 0) + (below_r > 0);
  if (brows > 0) out.eye_row_offset_px = (below_l + below_r) / brows * face.height / kWork;
  return out;
}

Acquisition acquireFromPoints(const std::vector<CameraModel>& cameras,
                              const std::vector<cv::Mat>& frames,
                              const std::vector<std::vector<cv::Point2d>>& points_px,
                              const AcquisitionParams& params) {
  Acquisition out;
  if (cameras.size() < 2 || frames.size() != cameras.size() || points_px.size() != cameras.size()) {
    out.error = fmt::format(
        "need >= 2 cameras with one frame and one point list each (got {} "
        "cameras, {} frames, {} point lists)",
        cameras.size(), frames.size(), points_px.size());
    return out;
  }
  std::vector<cv::Mat> grays(frames.size());
  for (std::size_t c = 0; c < frames.size(); ++c) {
    grays[c] = toGray(frames[c]);
    if (grays[c].empty()) {
      out.error = fmt::format("frame of camera {} is empty or not 8-bit grey/BGR", cameras[c].id);
      return out;
    }
  }
  FeaturePoints world;
  double sq = 0;
  int n_sq = 0;
  std::vector<bool> used(cameras.size(), false);
  for (int i = 0; i < kFeatureCount; ++i) {
    std::vector<CameraModel> cams;
    std::vector<cv::Point2d> px;
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      if (points_px[c].size() != static_cast<std::size_t>(kFeatureCount)) continue;
      const cv::Point2d& p = points_px[c][static_cast<std::size_t>(i)];
      if (!finite(p)) continue;
      cams.push_back(cameras[c]);
      px.push_back(p);
      used[c] = true;
    }
    if (cams.size() < 2) {
      out.error =
          fmt::format("feature {} is seen by {} view(s), needs 2", featureName(i), cams.size());
      return out;
    }
    const auto X = triangulate(cams, px);
    if (!X) {
      out.error =
          fmt::format("feature {} does not triangulate (degenerate geometry)", featureName(i));
      return out;
    }
    const double rms = reprojectionRms(cams, px, *X);
    if (!(rms <= params.max_reprojection_px)) {
      out.error = fmt::format("feature {}: reprojection {:.1f} px > {:.1f} px (views disagree)",
                              featureName(i), rms, params.max_reprojection_px);
      return out;
    }
    sq += rms * rms;
    ++n_sq;
    world[static_cast<std::size_t>(i)] = *X;
  }
  FeaturePoints model_points;
  const auto pose = headFrameFromPoints(world, params.model, model_points);
  if (!pose) {
    out.error =
        "the triangulated features do not form a face (eyes < 1 cm apart or mouth on "
        "the eye line)";
    return out;
  }
  out.model = makeModel(model_points, cameras.size(), params.model);
  out.pose = *pose;
  int with_templates = 0;
  for (std::size_t c = 0; c < cameras.size(); ++c)
    if (used[c] && updateTemplates(out.model, c, cameras[c], grays[c], out.pose, 1.0,
                                   params.max_template_angle_deg) > 0)
      ++with_templates;
  if (with_templates < 2) {
    out.error = "fewer than two views could cut feature templates (face at the image border?)";
    return out;
  }
  out.views = with_templates;
  out.reprojection_rms_px = n_sq ? std::sqrt(sq / n_sq) : 0;
  out.ok = true;
  return out;
}

Acquisition acquireMonocular(const std::vector<CameraModel>& cameras,
                             const std::vector<cv::Mat>& frames, std::size_t camera_index,
                             const FeaturePixels& features_px, const cv::Vec3d& head_centre_m,
                             const AcquisitionParams& params, double eye_row_offset_px) {
  Acquisition out;
  if (frames.size() != cameras.size() || camera_index >= cameras.size()) {
    out.error = fmt::format("{} frames for {} cameras, view {}", frames.size(), cameras.size(),
                            camera_index);
    return out;
  }
  cv::Vec3d C = head_centre_m;
  const cv::Vec3d& a = params.head_semi_axes_m;
  const cv::Vec3d& off = params.model.colour_centre_in_head_m;
  if (!std::isfinite(C[0]) || !std::isfinite(C[1]) || !std::isfinite(C[2]) || !(a[0] > 0) ||
      !(a[1] > 0) || !(a[2] > 0) || !std::isfinite(off[0]) || !std::isfinite(off[1]) ||
      !std::isfinite(off[2])) {
    out.error = "head centre or head axes not finite/positive";
    return out;
  }
  if (!std::isfinite(eye_row_offset_px) || eye_row_offset_px < 0) {
    out.error = "eye row offset not finite/non-negative";
    return out;
  }
  const cv::Mat gray = toGray(frames[camera_index]);
  if (gray.empty()) {
    out.error =
        fmt::format("frame of camera {} is empty or not 8-bit grey/BGR", cameras[camera_index].id);
    return out;
  }
  const CameraModel& cam = cameras[camera_index];
  const cv::Vec3d o = cam.centre();
  cv::Vec3d forward = o - C;
  forward[2] = 0;  // an upright head facing the camera
  if (cv::norm(forward) < 0.1) {
    out.error = "camera straight above the head: no facing direction";
    return out;
  }
  forward = cv::normalize(forward);
  const cv::Vec3d right = cv::normalize(forward.cross(cv::Vec3d(0, 0, 1)));
  const cv::Vec3d up = right.cross(forward);
  C -= right * off[0] + forward * off[1] + up * off[2];  // the colour centre -> the head's
  auto local = [&](const cv::Vec3d& v) {
    return cv::Vec3d(v.dot(right) / a[0], v.dot(forward) / a[1], v.dot(up) / a[2]);
  };
  // Where the ray through a pixel meets the generic head; nullopt (and out.error) when it
  // does not come near it.
  auto onHead = [&](const cv::Point2d& px, int i) -> std::optional<cv::Vec3d> {
    if (!finite(px)) {
      out.error = fmt::format("feature {} has no pixel", featureName(i));
      return std::nullopt;
    }
    const cv::Vec3d d = cam.rayDirection(px);
    const cv::Vec3d ol = local(o - C), dl = local(d);
    const double A = dl.dot(dl), B = ol.dot(dl), Cc = ol.dot(ol) - 1.0;
    const double h = B * B - A * Cc;
    // A ray that misses the generic head (centre or head size off): its closest approach.
    const double s = h >= 0 ? (-B - std::sqrt(h)) / A : -B / A;
    if (!(s > 0)) {
      out.error =
          fmt::format("feature {}: the head centre is behind camera {}", featureName(i), cam.id);
      return std::nullopt;
    }
    if (cv::norm(ol + dl * s) > 1.3) {  // a face detection that is not on this head
      out.error = fmt::format("feature {} is off the head around the given centre", featureName(i));
      return std::nullopt;
    }
    return o + d * s;
  };
  // The model's points (where its templates are cut), and those the pose is read from: the
  // same, but the eye features moved down to the eyes' row when they are the brows' ends
  // (eye_row_offset_px, findFaceFeatures).
  FeaturePoints world, pose_points;
  for (int i = 0; i < kFeatureCount; ++i) {
    const cv::Point2d& px = features_px[static_cast<std::size_t>(i)];
    const auto X = onHead(px, i);
    if (!X) return out;
    world[static_cast<std::size_t>(i)] = pose_points[static_cast<std::size_t>(i)] = *X;
    if (eye_row_offset_px > 0 && i < kMouthLeft) {  // the four eye corners
      const auto E = onHead(px + cv::Point2d(0, eye_row_offset_px), i);
      if (!E) return out;
      pose_points[static_cast<std::size_t>(i)] = *E;
    }
  }
  // The head frame: upright (no roll), with the yaw of the features' centroid around the
  // given centre. The pitch, from one view, has two cues: the elevation of that centroid
  // seen from the centre (the generic face's centroid sits at -head_centre_in_face_m), and
  // the frame of the six points on the ellipsoid, whose curvature puts the mouth corners
  // behind the eyes as the face tilts. Both move with the hint's height (some 0.6 and 0.5
  // degree per mm); the second also with every pixel of the eye-mouth distance, the first
  // with the generic face's proportions. The pitch is their mean. Measured (roomcast-eval
  // headpose --pair-auto, median pitch error, seeds 1-12 mean): level head 7.7 deg,
  // centroid 5.3, ellipsoid frame 5.9, their mean 5.4; unseen seeds 13-16: 7.9, 5.1, 5.4, 4.7.
  // Both read the eyes' row: with the brows' ends taken for the eye corners (1.5-2 px above
  // them on the synthetic classroom's faces) the pitch read 5 deg high. See
  // server/headpose/README.md (17).
  cv::Vec3d centroid(0, 0, 0);
  for (const auto& p : pose_points) centroid += p * (1.0 / kFeatureCount);
  const cv::Vec3d to_face = centroid - C;
  cv::Vec3d face_dir = to_face;
  face_dir[2] = 0;
  if (cv::norm(face_dir) < 0.01) {
    out.error = "the features sit above the head centre: no facing direction";
    return out;
  }
  const cv::Vec3d f_level = cv::normalize(face_dir), z(0, 0, 1);
  const cv::Vec3d r = f_level.cross(z);
  // Also the stereo path's sanity: eyes apart, mouth off the eye line.
  FeaturePoints unused;
  const auto feature_frame = headFrameFromPoints(pose_points, params.model, unused);
  if (!feature_frame) {
    out.error = "the features do not form a face on the head ellipsoid";
    return out;
  }
  const cv::Vec3d g = -params.model.head_centre_in_face_m;  // generic centroid, head frame
  const double centroid_pitch =
      std::atan2(to_face[2], cv::norm(face_dir)) - std::atan2(g[2], std::hypot(g[0], g[1]));
  const double frame_pitch = std::asin(std::clamp(feature_frame->R(2, 1), -1.0, 1.0));
  const double pitch = 0.5 * (centroid_pitch + frame_pitch);
  if (!(std::abs(pitch) <= params.max_monocular_pitch_deg * kDegToRad)) {
    out.error = fmt::format("the features put the face's pitch at {:.0f} deg (more than {:.0f})",
                            pitch / kDegToRad, params.max_monocular_pitch_deg);
    return out;
  }
  const cv::Vec3d f = f_level * std::cos(pitch) + z * std::sin(pitch);
  const cv::Vec3d u = r.cross(f);
  const RigidTransform pose = poseFromAxes(r, f, u, C);
  FeaturePoints model_points;
  for (int i = 0; i < kFeatureCount; ++i) model_points[i] = pose.R.t() * (world[i] - C);
  out.model = makeModel(model_points, cameras.size(), params.model);
  out.pose = pose;
  if (updateTemplates(out.model, camera_index, cam, gray, out.pose, 1.0,
                      params.max_template_angle_deg) < 4) {
    out.error = "fewer than four feature templates could be cut (face at the image border?)";
    return out;
  }
  out.views = 1;
  out.ok = true;
  return out;
}

namespace {

// The faces in `gray`: without a head centre, the whole frame's. With one, only those on the
// head: the detector runs on the square of 3 head heights around the head's projection,
// enlarged so the head is kDetectHeadPx tall (at most kMaxEnlarge times). A lecturer's face
// seen across a classroom is ~20 px wide, below the cascade's 24-px window (the synthetic
// classroom, seed 1: cam1 sees the face frontally at frames 580-780 with no detection). The
// square costs a fraction of the frame: a reacquisition is tried on every lost frame, and on
// the whole frame (then the square, where the frame had no face on the head) it took 276 ms
// per pair (median, roomcast-eval headpose --pair-auto, seed 1).
std::vector<cv::Rect> detectFaces(const cv::Mat& gray, const CameraModel& cam,
                                  UprightFaceDetector& detector,
                                  const std::optional<cv::Vec3d>& head_centre_m,
                                  const cv::Vec3d& head_semi_axes_m) {
  if (!head_centre_m) return detector.detectStandard(gray);
  constexpr double kDetectHeadPx = 96, kMaxEnlarge = 4;
  const auto centre = cam.project(*head_centre_m);
  const double depth = (cam.R * *head_centre_m + cam.t)[2];
  if (!centre || !(depth > 0)) return {};  // the head is not in front of this camera
  const double head_px = 2 * cam.K(1, 1) * head_semi_axes_m[2] / depth;  // head height
  const double half = 1.5 * head_px;
  const cv::Rect roi =
      cv::Rect(cv::Rect2d(centre->x - half, centre->y - half, 2 * half, 2 * half)) &
      cv::Rect({0, 0}, gray.size());
  if (roi.width < 8 || roi.height < 8) return {};
  const double scale = std::clamp(kDetectHeadPx / std::max(head_px, 1.0), 1.0, kMaxEnlarge);
  cv::Mat big;
  if (scale > 1.0)
    cv::resize(gray(roi), big, {}, scale, scale, cv::INTER_LINEAR);
  else
    big = gray(roi);
  // A face box is some half of the head's height: only sizes of 0.25-1.1 heads are scanned.
  const double head_big = head_px * scale;
  std::vector<cv::Rect> on_head;
  for (const cv::Rect& r : detector.detectSized(big, static_cast<int>(0.25 * head_big),
                                                static_cast<int>(std::ceil(1.1 * head_big))))
    on_head.emplace_back(roi.x + static_cast<int>(std::lround(r.x / scale)),
                         roi.y + static_cast<int>(std::lround(r.y / scale)),
                         std::max(1, static_cast<int>(std::lround(r.width / scale))),
                         std::max(1, static_cast<int>(std::lround(r.height / scale))));
  return on_head;
}

}  // namespace

Acquisition acquireAutomatic(const std::vector<CameraModel>& cameras,
                             const std::vector<cv::Mat>& frames, UprightFaceDetector& detector,
                             const AcquisitionParams& params,
                             const std::optional<cv::Vec3d>& head_centre_m) {
  Acquisition out;
  if (frames.size() != cameras.size()) {
    out.error = fmt::format("{} frames for {} cameras", frames.size(), cameras.size());
    return out;
  }
  std::vector<std::vector<cv::Point2d>> points(cameras.size());
  std::vector<double> eye_row_offset_px(cameras.size(), 0.0);
  int found = 0;
  std::string why;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const cv::Mat gray = toGray(frames[c]);
    if (gray.empty()) {
      out.error = fmt::format("frame of camera {} is empty or not 8-bit grey/BGR", cameras[c].id);
      return out;
    }
    const std::vector<cv::Rect> faces =
        detectFaces(gray, cameras[c], detector, head_centre_m, params.head_semi_axes_m);
    if (faces.empty()) continue;
    const auto largest = std::max_element(faces.begin(), faces.end(),
                                          [](auto& a, auto& b) { return a.area() < b.area(); });
    const auto features = findFaceFeatures(gray, *largest);
    if (!features) {
      why += fmt::format(" {}: face without eye/mouth cues;", cameras[c].id);
      continue;
    }
    points[c].assign(features->px.begin(), features->px.end());
    eye_row_offset_px[c] = features->eye_row_offset_px;
    ++found;
  }
  if (found == 1 && head_centre_m) {
    for (std::size_t c = 0; c < cameras.size(); ++c)
      if (points[c].size() == static_cast<std::size_t>(kFeatureCount)) {
        FeaturePixels px;
        std::copy(points[c].begin(), points[c].end(), px.begin());
        return acquireMonocular(cameras, frames, c, px, *head_centre_m, params,
                                eye_row_offset_px[c]);
      }
  }
  if (found < 2) {
    out.error = fmt::format("faces with features in {} view(s), need 2;{}", found, why);
    return out;
  }
  return acquireFromPoints(cameras, frames, points, params);
}

}  // namespace roomcast::headpose

// The headpose eval's helpers that are not the run itself: --set overrides and --dump images.
#include "eval_headpose_support.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace roomcast::eval {

using namespace roomcast::headpose;

void applyHeadPoseSet(TrackerParams& p, AcquisitionParams& a, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) throw std::runtime_error("--set wants name=value: " + kv);
  const std::string k = kv.substr(0, eq);
  const double v = std::stod(kv.substr(eq + 1));
  const std::map<std::string, double*> d{
      {"search_radius_px", &p.search_radius_px},
      {"min_correlation", &p.min_correlation},
      {"reliability_threshold", &p.reliability_threshold},
      {"max_feature_angle_deg", &p.max_feature_angle_deg},
      {"template_refresh_alpha", &p.template_refresh_alpha},
      {"refresh_min_reliability", &p.refresh_min_reliability},
      {"refine_min_reliability", &p.refine_min_reliability},
      {"recovery_min_reliability", &p.recovery_min_reliability},
      {"recovery_yaw_step_deg", &p.recovery_yaw_step_deg},
      {"hint_sigma_right_m", &p.hint_sigma_m[0]},
      {"hint_sigma_forward_m", &p.hint_sigma_m[1]},
      {"hint_sigma_up_m", &p.hint_sigma_m[2]},
      {"max_hint_right_m", &p.max_hint_offset_m[0]},
      {"max_hint_forward_m", &p.max_hint_offset_m[1]},
      {"max_hint_up_m", &p.max_hint_offset_m[2]},
      {"prior_position_m", &p.prior_position_m},
      {"prior_rotation_deg", &p.prior_rotation_deg},
      {"view_front_max_deg", &p.view_front_max_deg},
      {"view_side_min_deg", &p.view_side_min_deg},
      {"view_side_max_deg", &p.view_side_max_deg},
      {"view_back_min_deg", &p.view_back_min_deg},
      {"view_front_rho_margin", &p.view_front_rho_margin},
      {"view_order_tolerance_deg", &p.view_order_tolerance_deg},
  };
  const std::map<std::string, double*> model{
      {"colour_centre_right_m", &a.model.colour_centre_in_head_m[0]},
      {"colour_centre_forward_m", &a.model.colour_centre_in_head_m[1]},
      {"colour_centre_up_m", &a.model.colour_centre_in_head_m[2]},
  };
  if (auto it = model.find(k); it != model.end()) {
    *it->second = v;
    return;
  }
  if (k == "refine_model_from_stereo") {
    p.refine_model_from_stereo = v != 0;
    return;
  }
  if (k == "share_into_bare_cameras") {
    p.share_into_bare_cameras = v != 0;
    return;
  }
  if (k == "share_templates") {
    p.share_templates = v != 0;
    return;
  }
  if (k == "refine_frames") {
    p.refine_frames = static_cast<int>(v);
    return;
  }
  if (k == "refine_min_stereo") {
    p.refine_min_stereo = static_cast<int>(v);
    return;
  }
  if (auto it = d.find(k); it != d.end()) {
    *it->second = v;
    return;
  }
  if (k == "min_recovery_features") {
    p.min_recovery_features = static_cast<int>(v);
    return;
  }
  if (k == "recovery_recent_frames") {
    p.recovery_recent_frames = static_cast<int>(v);
    return;
  }
  throw std::runtime_error("--set: no tracker parameter " + k);
}

void dumpHeadPoseFrame(const std::string& dir, long frame, const std::vector<cv::Mat>& images,
                       const std::vector<int>& idx, const roomcast::SceneTruth& t,
                       const HeadPoseTracker& tracker, const HeadPoseResult* r) {
  constexpr int kCrop = 48, kZoom = 8;
  std::vector<cv::Mat> columns;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto& ct = t.cameras[static_cast<std::size_t>(idx[k])];
    const cv::Point2d origin(std::round(ct.x_px) - kCrop / 2, std::round(ct.y_px) - kCrop / 2);
    cv::Mat crop;
    cv::getRectSubPix(images[k], {kCrop, kCrop},
                      cv::Point2f(static_cast<float>(origin.x + kCrop / 2.0 - 0.5),
                                  static_cast<float>(origin.y + kCrop / 2.0 - 0.5)),
                      crop);
    cv::Mat big;
    cv::resize(crop, big, {}, kZoom, kZoom, cv::INTER_NEAREST);
    auto at = [&](const cv::Point2d& p) {
      return cv::Point(static_cast<int>((p.x - origin.x + 0.5) * kZoom),
                       static_cast<int>((p.y - origin.y + 0.5) * kZoom));
    };
    for (const auto& p : ct.face_points_px)
      if (std::isfinite(p.x)) cv::circle(big, at(p), 5, {0, 255, 0}, 1);
    if (r && k < r->projected_px.size())
      for (const auto& p : r->projected_px[k])
        if (std::isfinite(p.x))
          cv::drawMarker(big, at(p), r->reliable ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 0, 0),
                         cv::MARKER_CROSS, 9, 1);
    cv::putText(big, fmt::format("f{} {} angle {:.0f}", frame, ct.camera_id, ct.face_angle_deg),
                {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {255, 255, 255}, 1);
    if (r)
      cv::putText(big,
                  fmt::format("{} rel {:.2f} est {:.0f}", statusName(r->status), r->reliability,
                              k < r->face_angle_deg.size() ? r->face_angle_deg[k] : -1.0),
                  {4, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {255, 255, 255}, 1);
    // The templates of this camera, enlarged, in a strip.
    cv::Mat strip(6 * kZoom + 8, big.cols, CV_8UC3, cv::Scalar(40, 40, 40));
    if (tracker.hasModel() && k < tracker.model().templates.size())
      for (int i = 0; i < kFeatureCount; ++i) {
        const cv::Mat& T = tracker.model().templates[k][static_cast<std::size_t>(i)];
        if (T.empty()) continue;
        cv::Mat t8, t3, tb;
        T.convertTo(t8, CV_8U);
        cv::cvtColor(t8, t3, cv::COLOR_GRAY2BGR);
        const int side = std::min(strip.rows - 4, big.cols / kFeatureCount - 4);
        cv::resize(t3, tb, {side, side}, 0, 0, cv::INTER_NEAREST);
        tb.copyTo(strip(cv::Rect(i * (big.cols / kFeatureCount) + 2, 2, side, side)));
      }
    cv::Mat col;
    cv::vconcat(big, strip, col);
    columns.push_back(col);
  }
  cv::Mat out;
  cv::hconcat(columns, out);
  cv::imwrite(fmt::format("{}/f{:04d}.png", dir, frame), out);
}

}  // namespace roomcast::eval

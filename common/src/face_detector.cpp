#include "roomcast/common/face_detector.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace roomcast {

UprightFaceDetector::UprightFaceDetector() : UprightFaceDetector(Params{}) {}

UprightFaceDetector::UprightFaceDetector(Params params) : params_(std::move(params)) {
  if (!cascade_.load(params_.cascade_path))
    throw std::runtime_error("cannot load face cascade " + params_.cascade_path +
                             " (Debian package opencv-data)");
}

cv::Matx23d uprightWarp(cv::Size frame, double roll_deg, double scale, cv::Size& canvas) {
  const cv::Point2f centre((frame.width - 1) * 0.5f, (frame.height - 1) * 0.5f);
  cv::Mat m = cv::getRotationMatrix2D(centre, -roll_deg, scale);
  const double r = roll_deg * CV_PI / 180.0;
  const double c = std::abs(std::cos(r)), s = std::abs(std::sin(r));
  canvas.width = static_cast<int>(std::ceil(scale * (frame.width * c + frame.height * s)));
  canvas.height = static_cast<int>(std::ceil(scale * (frame.width * s + frame.height * c)));
  m.at<double>(0, 2) += (canvas.width - 1) * 0.5 - centre.x;
  m.at<double>(1, 2) += (canvas.height - 1) * 0.5 - centre.y;
  cv::Matx23d out;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = m.at<double>(i, j);
  return out;
}

std::vector<cv::Rect> UprightFaceDetector::runCascade(const cv::Mat& gray, int min_face_px,
                                                      int max_face_px) {
  std::vector<cv::Rect> faces;
  if (gray.empty()) return faces;
  const int min_px = std::max(1, min_face_px);
  const int max_px = max_face_px > 0 ? std::max(min_px, max_face_px) : 0;
  cascade_.detectMultiScale(gray, faces, params_.scale_factor, params_.min_neighbors, 0,
                            cv::Size(min_px, min_px), cv::Size(max_px, max_px));
  return faces;
}

std::vector<cv::Rect> UprightFaceDetector::detectSized(const cv::Mat& frame, int min_px,
                                                       int max_px) {
  if (frame.empty() || max_px < params_.min_face_px) return {};
  const int lo = std::max(min_px, params_.min_face_px);
  if (frame.channels() == 1) return runCascade(frame, lo, max_px);
  cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  return runCascade(gray_, lo, max_px);
}

std::vector<cv::Rect> UprightFaceDetector::detectStandard(const cv::Mat& frame) {
  if (frame.empty()) return {};
  if (frame.channels() == 1) return runCascade(frame, params_.min_face_px);
  cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  return runCascade(gray_, params_.min_face_px);
}

std::vector<FaceDetection> UprightFaceDetector::detect(const cv::Mat& frame, double roll_deg) {
  std::vector<FaceDetection> out;
  if (frame.empty() || !std::isfinite(roll_deg)) return out;
  roll_deg = std::remainder(roll_deg, 360.0);
  if (std::abs(roll_deg) < params_.skip_below_deg) {
    for (const cv::Rect& r : detectStandard(frame))
      out.push_back(
          {cv::RotatedRect((r.tl() + r.br()) * 0.5, cv::Size2f(r.size()), 0.f), roll_deg});
    return out;
  }
  if (frame.channels() == 1) {
    gray_ = frame;
  } else {
    cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  }
  cv::Size canvas;
  uprightWarp(frame.size(), roll_deg, 1.0, canvas);
  const double area_ratio =
      static_cast<double>(canvas.area()) / static_cast<double>(std::max(1, frame.size().area()));
  const double scale = area_ratio > params_.max_canvas_area_ratio
                           ? std::sqrt(params_.max_canvas_area_ratio / area_ratio)
                           : 1.0;
  const cv::Matx23d warp = uprightWarp(frame.size(), roll_deg, scale, canvas);
  cv::warpAffine(gray_, canvas_, warp, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(0));
  const int min_px = static_cast<int>(std::lround(params_.min_face_px * std::min(1.0, scale)));
  cv::Matx23d inverse;
  cv::invertAffineTransform(warp, inverse);
  for (const cv::Rect& r : runCascade(canvas_, std::max(20, min_px))) {
    const cv::Point2d c(r.x + r.width * 0.5, r.y + r.height * 0.5);
    const cv::Point2d o(inverse(0, 0) * c.x + inverse(0, 1) * c.y + inverse(0, 2),
                        inverse(1, 0) * c.x + inverse(1, 1) * c.y + inverse(1, 2));
    // The upright box appears rotated counter-clockwise by roll in the frame; OpenCV's
    // RotatedRect angle is clockwise.
    out.push_back({cv::RotatedRect(o, cv::Size2f(r.width / scale, r.height / scale),
                                   static_cast<float>(-roll_deg)),
                   roll_deg});
  }
  return out;
}

std::vector<FaceDetection> UprightFaceDetector::detectBruteForce(const cv::Mat& frame,
                                                                 int rotations) {
  std::vector<FaceDetection> all;
  rotations = std::max(1, rotations);
  const double saved_skip = params_.skip_below_deg;
  const double saved_ratio = params_.max_canvas_area_ratio;
  params_.skip_below_deg = 0.5;
  params_.max_canvas_area_ratio = 1e9;  // brute force searches the full canvas
  for (int k = 0; k < rotations; ++k) {
    const double roll = -180.0 + 360.0 * k / rotations;
    for (auto& d : detect(frame, roll)) all.push_back(d);
  }
  params_.skip_below_deg = saved_skip;
  params_.max_canvas_area_ratio = saved_ratio;
  // Merge detections of the same face found at neighbouring rotations: keep the first.
  std::vector<FaceDetection> merged;
  for (const auto& d : all) {
    bool dup = false;
    for (const auto& m : merged) {
      const double dist = cv::norm(d.box.center - m.box.center);
      if (dist < 0.5 * std::max(m.box.size.width, d.box.size.width)) {
        dup = true;
        break;
      }
    }
    if (!dup) merged.push_back(d);
  }
  return merged;
}

}  // namespace roomcast

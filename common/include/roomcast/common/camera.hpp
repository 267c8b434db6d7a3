#pragma once
// Calibrated pinhole camera (K, distortion, R, t, image size) and multi-view geometry.
// World-to-camera convention as OpenCV: x_cam = R * X_world + t. Files are OpenCV
// FileStorage YAML: `camera_matrix`, `distortion_coefficients`, `image_width`,
// `image_height`, `rotation_matrix` (or `R`), `translation` (or `T`); a stereo file from
// OpenCV's stereo_calib sample (`M1 D1 M2 D2 R T`) loads as two cameras. Pure computation.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast {

struct CameraModel {
  std::string id;
  cv::Size image_size{640, 480};
  cv::Matx33d K = cv::Matx33d::eye();
  // OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]]] (4, 5, 8, 12 or 14
  // numbers, as cv::projectPoints takes them); empty = none.
  std::vector<double> distortion;
  cv::Matx33d R = cv::Matx33d::eye();  // world -> camera rotation
  cv::Vec3d t{0, 0, 0};                // world -> camera translation (m)

  cv::Vec3d centre() const;        // camera centre in world coordinates
  cv::Matx34d projection() const;  // P = K [R | t]
  // Projects a world point through the full model (with distortion). nullopt when the
  // point is behind the camera.
  std::optional<cv::Point2d> project(const cv::Vec3d& world) const;
  // Removes lens distortion from a pixel: the ideal pinhole pixel (same K). Exact inverse of
  // distortPixel (Newton-refined) within the region where the distortion is monotonic.
  cv::Point2d undistortPixel(const cv::Point2d& pixel) const;
  // Adds lens distortion to an ideal pinhole pixel.
  cv::Point2d distortPixel(const cv::Point2d& ideal) const;
  // Unit ray direction in world coordinates through a (distorted) pixel.
  cv::Vec3d rayDirection(const cv::Point2d& pixel) const;
};

// A line a x + b y + c = 0 in pixels, normalised so a^2 + b^2 = 1.
struct Line2d {
  double a = 0, b = 0, c = 0;
};

// Camera from an OpenCV FileStorage YAML file or text. Throws std::runtime_error naming
// the file and the missing key.
CameraModel loadCamera(const std::string& path, const std::string& id = "");
CameraModel parseCamera(const std::string& yaml_text, const std::string& id = "",
                        const std::string& origin = "<memory>");
void saveCamera(const CameraModel& camera, const std::string& path);
std::string cameraToYaml(const CameraModel& camera);
// Stereo file (M1 D1 M2 D2 R T [, image_width, image_height]): left at the origin, ids
// "left" and "right". Throws std::runtime_error naming the file and the missing key.
std::pair<CameraModel, CameraModel> loadStereo(const std::string& path);
// The same from the two files OpenCV's stereo_calib sample writes: intrinsics.yml (M1 D1 M2
// D2) and extrinsics.yml (R T ...).
std::pair<CameraModel, CameraModel> loadStereo(const std::string& intrinsics_path,
                                               const std::string& extrinsics_path);

// Fundamental matrix F with x_b^T F x_a = 0 for ideal (undistorted) pixels, scaled to unit
// Frobenius norm. All zeros when the two centres coincide (no epipolar geometry).
cv::Matx33d fundamentalMatrix(const CameraModel& a, const CameraModel& b);
// Epipolar line in image b of ideal pixel x_a.
Line2d epipolarLine(const cv::Matx33d& F, const cv::Point2d& x_a);
// Epipolar line in camera b's ideal image of a (distorted) pixel of camera a.
Line2d epipolarLine(const CameraModel& a, const CameraModel& b, const cv::Point2d& pixel_a);
double pointLineDistance(const Line2d& line, const cv::Point2d& p);
// Intersection of two lines; nullopt when (nearly) parallel.
std::optional<cv::Point2d> intersectLines(const Line2d& l1, const Line2d& l2);
// N-view linear triangulation (DLT, Eigen SVD) from distorted pixels. Needs >= 2 views.
std::optional<cv::Vec3d> triangulate(const std::vector<CameraModel>& cameras,
                                     const std::vector<cv::Point2d>& pixels);
// RMS reprojection error (px) of a world point over the given views.
double reprojectionRms(const std::vector<CameraModel>& cameras,
                       const std::vector<cv::Point2d>& pixels, const cv::Vec3d& world);

// Calibration against the frames a camera delivers. A calibration is made for one image size;
// a video may be a few pixels smaller or larger (Pose2Sim's cam01/cam02 videos are 1080 wide
// against 1088 in their calibration: the encoder cropped to a multiple of 8). The rule:
// - the same size: the calibration as it is;
// - every axis within kCalibrationCropFraction (2 %) of the calibration's size: the frame is
//   taken as the centred crop (or centred border, when larger) of the calibrated image, so the
//   principal point moves by half the difference per axis (cx' = cx - (W - w) / 2) and the
//   image size becomes the frame's; K's focal lengths, the distortion and the pose are kept
//   (distortion acts around the principal point, so a crop leaves it valid);
// - anything else is refused: a scaled or wrong calibration would put every epipolar line
//   and triangulated head in the wrong place.
inline constexpr double kCalibrationCropFraction = 0.02;

struct CalibrationFit {
  bool ok = false;
  bool adjusted = false;  // the principal point was moved (sizes differ within the rule)
  CameraModel camera;     // the calibration for `frame` (when ok)
  std::string message;    // why it was refused, or what was adjusted ("" when unchanged)
};
// Applies the rule to `calibration` for frames of size `frame`. `calibration_origin` and
// `frame_origin` name the calibration file and the video (or worker) in the message, e.g.
// "camera cam01: calibration cam01.yml is 1088x1920 but video cam01.mp4 is 540x960 (more than
// 2 % per axis): refused".
CalibrationFit fitCalibrationToFrame(const CameraModel& calibration, cv::Size frame,
                                     const std::string& calibration_origin,
                                     const std::string& frame_origin);

// A camera looking from `position` towards `target` with `up` roughly up (world z-up),
// horizontal field of view `hfov_deg`, image `size`.
CameraModel lookAtCamera(const std::string& id, const cv::Vec3d& position, const cv::Vec3d& target,
                         double hfov_deg, cv::Size size, const cv::Vec3d& up = {0, 0, 1});

}  // namespace roomcast

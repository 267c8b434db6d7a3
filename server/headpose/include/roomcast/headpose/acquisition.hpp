#pragma once
// Acquisition of the 3-D facial model (seed §4.1): automatically (a face detector in every
// view, then the eyes and the mouth inside each face by dark-blob cues on the binarised
// intensity, the features paired across views by their label and checked against the
// epipolar geometry, triangulated) or from given image points (the seed's "manual" mode:
// someone clicked the six corners). Either way the model's templates are cut from the
// frames at the reprojection of the triangulated model.
//
// Units: pixels (distorted, as the cameras deliver them), metres in the room frame.
// Pure computation; acquireAutomatic uses the caller's face detector, which is not
// thread-safe, so one call at a time per detector.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/face_detector.hpp"
#include "roomcast/headpose/facial_model.hpp"

namespace roomcast::headpose {

struct AcquisitionParams {
  ModelParams model;
  // Monocular acquisition: a generic head ellipsoid (right, forward, up semi-axes, m; an
  // adult head is about 15 x 19 x 23 cm) around the given head centre, facing the camera.
  cv::Vec3d head_semi_axes_m{0.075, 0.095, 0.115};
  double max_reprojection_px = 3.0;    // RMS over the views of every feature
  double max_template_angle_deg = 70;  // templates are cut only where the feature faces the camera
  // Monocular acquisition: a face whose estimated pitch is beyond this is not taken (a
  // feature found off its corner; the upright cascade finds faces within about 30 deg).
  double max_monocular_pitch_deg = 40;
};

struct Acquisition {
  bool ok = false;
  std::string error;  // why not, when !ok
  FacialModel model;
  RigidTransform pose;  // head -> room at acquisition
  double reprojection_rms_px = 0;
  int views = 0;  // cameras that contributed
};

// The six features found in a face (findFaceFeatures).
struct FaceFeatures {
  FeaturePixels px;  // in the model's order
  // How far (pixels) below the eye features the eyes' row lies: an eye band's darkest blob is
  // often the brow, and its ends are then the eye features (they track well; the eye's own
  // dark part at a classroom's 15-20 px faces is its iris, narrower than the eye), with the
  // eye below them. 0 when the blobs were the eyes. The pose is read at the eyes' row
  // (acquireMonocular).
  double eye_row_offset_px = 0;
};

// The six features inside a face box of a grey image (CV_8U), or nullopt when the cues are
// not there (no two eye blobs, no mouth). The face must be roughly upright and seen from the
// front or the side.
std::optional<FaceFeatures> findFaceFeatures(const cv::Mat& gray, const cv::Rect& face);

// Manual mode. points_px[c] holds the six features in camera c (NaN or an empty vector =
// not seen); at least two views must see every feature. frames[c]: CV_8UC3 BGR or CV_8UC1.
Acquisition acquireFromPoints(const std::vector<CameraModel>& cameras,
                              const std::vector<cv::Mat>& frames,
                              const std::vector<std::vector<cv::Point2d>>& points_px,
                              const AcquisitionParams& params = {});

// One view and a head centre known from elsewhere (the colour trackers' ellipses,
// triangulated; the head centre is taken `model.colour_centre_in_head_m` behind it, the head
// facing the camera): each feature's ray is intersected with a generic head ellipsoid around
// that centre that faces camera `camera_index`; templates are cut in that view only
// (the tracker gives the other cameras theirs once its pose is reliable). The head frame is
// upright (no roll), its yaw the direction of the features' centroid from the centre, its
// pitch the mean of two cues (that centroid's elevation, and the frame the points on the
// ellipsoid define), its origin the given centre. The fallback
// when a frontal face detector fires in one view at a time, which is what wide classroom
// baselines give: a face frontal to one camera is seen from the side or back by the others.
// `eye_row_offset_px` (FaceFeatures): the eye features are the brows' ends and the eyes lie
// that far below them; the model keeps the given points, the pose is read at the eyes.
Acquisition acquireMonocular(const std::vector<CameraModel>& cameras,
                             const std::vector<cv::Mat>& frames, std::size_t camera_index,
                             const FeaturePixels& features_px, const cv::Vec3d& head_centre_m,
                             const AcquisitionParams& params = {}, double eye_row_offset_px = 0);

// Automatic mode: the detector's standard (upright) cascade in each frame, the largest
// face, findFaceFeatures, then as acquireFromPoints when two or more views have features.
// With a `head_centre_m` and features in one view only: acquireMonocular on that view. With
// a `head_centre_m`, the cascade runs only on the square of three head heights around the
// head's projection, enlarged to a head of ~96 px (at most 4x): a face across a classroom is
// below the cascade's 24-px window, and faces off the head are not this head's.
Acquisition acquireAutomatic(const std::vector<CameraModel>& cameras,
                             const std::vector<cv::Mat>& frames, UprightFaceDetector& detector,
                             const AcquisitionParams& params = {},
                             const std::optional<cv::Vec3d>& head_centre_m = std::nullopt);

// frame -> CV_8UC1 (BGR converted, grey shared). Empty for other types.
cv::Mat toGray(const cv::Mat& frame);

}  // namespace roomcast::headpose

#pragma once
// The 3-D facial model of the seed's stereo face tracker (Matsumoto et al., §4.1): six
// facial features (the corners of the eyes and of the mouth) with their 3-D coordinates in
// a head frame, a small grey template of each feature per camera, and a low-resolution
// template of the whole face per camera (for error recovery).
//
// Head frame: x to the person's right, y forward (where the face looks), z up; origin at
// the head centre, which sits `head_centre_in_face_m` (right, forward, up) from the
// features' centroid. Units: metres for points, pixels for templates. Feature order is
// SceneTruth::face_points_m's: left eye outer, left eye inner, right eye inner, right eye
// outer, mouth left, mouth right ("left" = the person's left). Plain data plus pure
// functions; thread-safe as long as no one writes the model being read.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/headpose/rigid_fit.hpp"

namespace roomcast::headpose {

inline constexpr int kFeatureCount = 6;
enum Feature : int {
  kLeftEyeOuter = 0,
  kLeftEyeInner = 1,
  kRightEyeInner = 2,
  kRightEyeOuter = 3,
  kMouthLeft = 4,
  kMouthRight = 5
};
const char* featureName(int feature);

using FeaturePoints = std::array<cv::Vec3d, kFeatureCount>;
using FeaturePixels = std::array<cv::Point2d, kFeatureCount>;

struct ModelParams {
  // Feature template side: this fraction of the outer-eye-corner distance in pixels,
  // odd, at least min_template_px.
  double template_eye_fraction = 0.6;
  int min_template_px = 7;
  int max_template_px = 31;
  // Whole-face template: a square of this many outer-eye distances around the features'
  // centroid, stored at face_template_scale of the full resolution.
  double face_template_eye_spans = 2.2;
  double face_template_scale = 0.5;
  // Head centre relative to the features' centroid in the face frame (right, forward, up),
  // metres: an adult head's centre is about 9 cm behind the eye/mouth corners (the synthetic
  // head's: 8.8 cm behind their centroid, 1.1 cm above it).
  cv::Vec3d head_centre_in_face_m{0.0, -0.088, 0.011};
  // How far the direction from the mouth corners' midpoint to the eye corners' leans
  // forward of the head's up, degrees: the eyes stand further out of the head than the
  // mouth corners, so a head frame whose up were that direction would read the pitch this
  // much too low. The synthetic head's: 2.8 (eye corners 2.6 mm in front of the mouth
  // corners, 54 mm above them).
  double eye_line_tilt_deg = 2.8;
  // The point of the head that the colour trackers' centre marks (their ellipses' centres
  // triangulated: the hints of hintPosition() and acquireAutomatic()), in the head frame
  // (right, forward, up) from the head centre, metres. Not the head centre: the trackers hold
  // the skin and hair they see, so their centre lies in front of and below it. The default
  // is the offset measured on the synthetic classroom against the truth (docs/notes/headpose.md,
  // (12)); the room file's headpose.colour_centre_in_head_m sets it for the editor.
  cv::Vec3d colour_centre_in_head_m{0.0, 0.011, -0.013};
};

struct FacialModel {
  FeaturePoints points_m{};  // head frame
  FeaturePoints normals{};   // unit outward directions (head centre -> feature), head frame
  // templates[camera][feature]: CV_32F grey, empty when that camera has none yet.
  std::vector<std::array<cv::Mat, kFeatureCount>> templates;
  std::vector<cv::Mat> face_templates;  // per camera, CV_32F, low resolution; may be empty
  // Beyond the seed (wide baselines, turning heads): each feature's surroundings in the view
  // its template was cut from (CV_32F, side 2 * template_px + 1, empty = none) and that
  // view's local affine map of the feature's tangent plane (pixels per metre along the head's
  // right and the plane's up, featureJacobian), so a search can warp it to the view it
  // expects: a face turned 60 degrees is foreshortened by half, in this camera or another.
  std::vector<std::array<cv::Mat, kFeatureCount>> textures;
  std::vector<std::array<cv::Matx22d, kFeatureCount>> texture_jacobians;
  int template_px = 7;  // side of the feature templates
  ModelParams params;

  bool hasTemplate(std::size_t camera, int feature) const {
    return camera < templates.size() &&
           !templates[camera][static_cast<std::size_t>(feature)].empty();
  }
  // Whether `camera` has a template of any feature.
  bool hasTemplates(std::size_t camera) const {
    if (camera >= templates.size()) return false;
    for (const auto& t : templates[camera])
      if (!t.empty()) return true;
    return false;
  }
  // Centroid of the feature points in the head frame.
  cv::Vec3d featureCentroid() const;
};

// The head frame of six measured feature points (room frame): right from the eye and mouth
// corner pairs, up from the mouth towards the eyes, forward = up x right. Returns the head
// pose (head -> room) and fills `model_points` (head frame). nullopt for non-finite points,
// eyes closer than 1 cm, or a mouth on the eye line.
std::optional<RigidTransform> headFrameFromPoints(const FeaturePoints& world_points,
                                                  const ModelParams& params,
                                                  FeaturePoints& model_points);
// The same where only the `measured` points are known (the others, e.g. a model's guess,
// only follow the frame): right from the left-right pairs measured on both sides (at least
// one), up from their eye midpoint to the mouth's when an eye pair and the mouth pair are
// measured, else the input frame's z made orthogonal to right (points given in a head
// frame: its up, so the pitch stays).
std::optional<RigidTransform> headFrameFromPoints(const FeaturePoints& points,
                                                  const std::array<bool, kFeatureCount>& measured,
                                                  const ModelParams& params,
                                                  FeaturePoints& model_points);

// The unit outward direction (head centre -> feature) of each head-frame point: a model's
// normals.
FeaturePoints outwardNormals(const FeaturePoints& model_points);

// A model with these head-frame points and no templates yet, for `cameras` cameras.
FacialModel makeModel(const FeaturePoints& model_points, std::size_t cameras,
                      const ModelParams& params = {});

// Projects the model at `pose` into `camera` (distorted pixels; NaN behind the camera).
FeaturePixels projectModel(const FacialModel& model, const RigidTransform& pose,
                           const CameraModel& camera);

// Angle (degrees) between the face's forward direction and the direction from the head
// centre to the camera centre: 0 = the camera sees the face frontally.
double faceCameraAngleDeg(const RigidTransform& pose, const CameraModel& camera);
// The same towards any point of the room.
double faceAngleDeg(const RigidTransform& pose, const cv::Vec3d& point_m);
// Angle (degrees) between a feature's outward normal and the direction to the camera.
double featureCameraAngleDeg(const FacialModel& model, int feature, const RigidTransform& pose,
                             const CameraModel& camera);

// The local affine map (2x2, pixels per metre) from feature `feature`'s tangent plane (axes:
// the head's right made orthogonal to the feature normal, and normal x right) to `camera`'s
// image at `pose`; nullopt when the feature is behind the camera or the map is degenerate.
std::optional<cv::Matx22d> featureJacobian(const FacialModel& model, int feature,
                                           const RigidTransform& pose, const CameraModel& camera);

// Feature `feature`'s texture of camera `source_camera` warped to a view whose tangent-plane
// map is `target` (featureJacobian): a template_px x template_px CV_32F template, empty
// when that camera has no texture or the warp would read beyond it (the target view
// compresses the texture by more than half: a feature seen nearly edge-on).
cv::Mat warpedTemplate(const FacialModel& model, std::size_t source_camera, int feature,
                       const cv::Matx22d& target);

// Cuts (alpha = 1) or blends (0 < alpha < 1) the templates of camera `camera_index` from
// its grey image `gray` (CV_8U) at the model's projection; features whose normal makes more
// than `max_angle_deg` with the camera direction, or that fall outside the image, are left
// as they are. Sets the template size from the projected eye distance when the model has
// no template at all yet. Returns the number of feature templates written.
int updateTemplates(FacialModel& model, std::size_t camera_index, const CameraModel& camera,
                    const cv::Mat& gray, const RigidTransform& pose, double alpha,
                    double max_angle_deg);

// Yaw (azimuth in the room's x-y plane) and pitch (elevation) of the pose's forward
// direction, degrees; the synthetic scene's convention.
void yawPitchDeg(const RigidTransform& pose, double& yaw_deg, double& pitch_deg);

// The head pose whose rotation has the columns right, forward, up (unit, orthogonal: the
// head frame's axes in the room) and whose origin is `t`.
RigidTransform poseFromAxes(const cv::Vec3d& right, const cv::Vec3d& forward, const cv::Vec3d& up,
                            const cv::Vec3d& t);
// An upright head (no roll) at `t` facing yaw and pitch (degrees, as yawPitchDeg gives).
RigidTransform uprightPose(double yaw_deg, double pitch_deg, const cv::Vec3d& t);

}  // namespace roomcast::headpose

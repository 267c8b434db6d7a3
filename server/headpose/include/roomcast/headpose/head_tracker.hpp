#pragma once
// Stereo (multi-view) face tracking, the seed's loop (Matsumoto et al., §4.2-4.3), for two
// or more calibrated cameras that see the head:
//   1. each feature is searched near its predicted projection with normalized correlation
//      (cv::matchTemplate, TM_CCOEFF_NORMED) in the camera that sees it most frontally,
//   2. matched in the other views along its epipolar line (a band of epipolar_band_px),
//   3. triangulated; its reliability is the product of its two best correlations,
//   4. the rigid model is fitted to the 3-D measurements weighted by reliability (weighted
//      Kabsch: the virtual springs' minimum-energy pose), one outlier-reweighting pass,
//   5. (beyond the seed) refined on the 2-D measurements of every view (weighted
//      Gauss-Newton on the reprojection error): wide classroom baselines see many features
//      in one view only, where step 3 has nothing to triangulate,
//   6. the model is reprojected to set the next search windows; a camera without templates
//      cuts its own at its first reliable pose (fixed by default, as the seed's model;
//      template_refresh_alpha > 0 blends them at the reprojected positions while reliable);
//   7. overall reliability (sum of feature reliabilities / 6) below reliability_threshold
//      -> error recovery: the low-resolution whole-face template is searched in every view,
//      the face centres triangulated, a few head orientations tried; tracking resumes when
//      one of them is reliable.
// Output per frame: head position (m, room frame) and orientation, reliability, and for
// every camera the angle between the face's forward direction and the camera.
//
// Units: metres, degrees, distorted pixels. Lifecycle: construct with the cameras, give it
// a model (setModel, from acquisition.hpp), then track() every frame set. Not thread-safe:
// one owner (in the editor, HeadPoseService's thread). Bad input (wrong frame count,
// empty or wrongly sized frames) is a result with status kBadInput, and the state is
// unchanged. Why each "beyond the seed" step below: docs/notes/headpose.md.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/headpose/face_texture.hpp"
#include "roomcast/headpose/facial_model.hpp"
#include "roomcast/headpose/rigid_fit.hpp"

namespace roomcast::headpose {

struct TrackerParams {
  double search_radius_px = 6;          // feature search window half size around the prediction
  double epipolar_band_px = 1.5;        // second-view match: this far from the epipolar line
  double min_correlation = 0.5;         // a view's match below this is no measurement
  double reliability_threshold = 0.25;  // below: lost, error recovery
  double max_feature_angle_deg = 70;    // a feature is searched where its normal faces the camera
  // Template blend per reliable frame, at the fitted model's reprojection (0 = fixed: a
  // camera's templates are cut once, at acquisition or at its first reliable pose, as the
  // seed's fixed model): a blend at a pose that is off moves the templates with it.
  double template_refresh_alpha = 0.0;
  // Templates are cut (a camera's first) or refreshed only on frames at least this reliable:
  // with fixed templates a cut at a pose that is off stays.
  double refresh_min_reliability = 0.6;
  double outlier_distance_m = 0.012;  // 3-D residual beyond which a spring is weakened
  bool refine_reprojection = true;    // step 5
  double pixel_sigma_px = 1.0;        // Huber scale of the 2-D residuals
  double prior_position_m = 0.05;     // weak pull towards the predicted pose (per frame) ...
  double prior_rotation_deg = 10;     // ... which keeps a one-view frame well-posed
  // How far the fit trusts a hintPosition() head centre, along the pose's right, forward and
  // up (m).
  cv::Vec3d hint_sigma_m{0.03, 0.03, 0.03};
  // Beyond the seed: a pose (tracked or recovered) whose head centre lies outside this
  // ellipsoid around the centre the frame's hint implies (semi-axes along the pose's right,
  // forward and up; colour_centre_in_head_m) is not reliable (any axis 0 = off): the features
  // can hold a wrong model with high reliability that the hint's pull cannot bring back. A
  // wrong heading or pitch of features that sit right in the image moves the head centre
  // sideways or up and down (9 cm behind them: 20 degrees is 3 cm), and that is where the
  // hint is exact; along the face's forward direction it is loose. Hence an ellipsoid, tight
  // across and loose along.
  cv::Vec3d max_hint_offset_m{0.03, 0.05, 0.04};
  // Beyond the seed: what the colour trackers' best target model (front, side, back) says
  // about the face angle to their camera (hintViews()). A pose, tracked or recovered, whose
  // face angle to a hinted camera lies outside its view's range is not reliable, and the
  // recoveries skip such headings. The ranges are wide: the views are a coarse but reliable
  // cue. Catches the poses whose face looks at a camera that sees the back of the head (an
  // appearance recovery on the face's outline, a feature fit locked on a wrong heading).
  double view_front_max_deg = 100;
  double view_side_min_deg = 20;
  double view_side_max_deg = 160;
  double view_back_min_deg = 50;
  // ... and their front rho (smoothed): a camera whose front rho beats another's by
  // view_front_rho_margin sees the face more frontally, so a pose that has its face angle
  // more than view_order_tolerance_deg above the other's is not reliable. Catches the heading
  // turned towards the wrong camera of a pair that both see the face.
  double view_front_rho_margin = 0.03;
  double view_order_tolerance_deg = 20;
  double recovery_radius_px = 60;  // face search around the last or hinted position
  int min_recovery_features = 5;   // a recovery needs this many features measured ...
  // ... and this reliability (every heading is tried: a wrong one must not pass by chance)
  double recovery_min_reliability = 0.5;
  double recovery_yaw_step_deg = 15;    // appearance recovery: upright heads, headings this apart
  int recovery_recent_frames = 15;      // ... around the last position while lost this briefly
  double min_face_correlation = 0.5;    // whole-face template match to count
  double max_face_reprojection_px = 6;  // face centres of two views must agree this well
  // Beyond the seed: templates are warped to the predicted view (the feature's tangent-plane
  // affine map, facial_model.hpp) before the search, so a face that turned since they were
  // cut still correlates; and a camera without a template of a feature searches with the
  // best other camera's, warped to its view (share_templates) -- but only a camera that has
  // templates of its own (share_into_bare_cameras, off). A bare camera (the second view of a
  // monocular model) waits for a reliable pose to cut its own: warped across 60 degrees, the
  // shared templates match a few pixels off, and the side view's matches set the depth that
  // the frontal view's small eye span hardly tells.
  bool warp_templates = true;
  bool share_templates = true;
  bool share_into_bare_cameras = false;
  // Beyond the seed: the model's 3-D points and head frame re-derived from stereo. A model
  // acquired in one view (acquireMonocular: a generic head around the colour trackers' centre,
  // its heading guessed from where the features sit on it) carries that guess's error.
  // While the pose is reliable with at least refine_min_stereo triangulated features, their
  // positions in the head frame are averaged; every refine_frames such frames (each feature
  // seen in a third of them) the model takes the averaged points and the head frame they
  // define (headFrameFromPoints: right from the corner pairs, up from the mouth to the eyes),
  // as a stereo acquisition would.
  // Off by default: the monocular acquisition reads the pitch at the eyes' row
  // (acquisition.hpp, FaceFeatures), which is what this corrected, and with it on the
  // synthetic classroom's figures are worse.
  bool refine_model_from_stereo = false;
  int refine_frames = 15;
  int refine_min_stereo = 4;
  double refine_min_reliability = 0.45;  // ... on frames at least this reliable
  // Beyond the seed: the head's appearance on an ellipsoid (face_texture.hpp), learnt while
  // reliable. Recovery renders it at upright heads of every heading around the candidate
  // centres and keeps the one that correlates best (appearance score: normalized
  // correlation over the known pixels, the best 2-D shift within appearance_shift_px); a
  // recovery needs appearance_min_score. While tracking, a pose whose appearance score
  // falls below appearance_lost_score is not reliable (the features have slid off).
  // Off by default: it recovers the right heading where the feature search does not (unit
  // test), but its recovered poses are some 10 degrees off and the tracker keeps that bias.
  bool use_appearance = false;
  double appearance_learn_alpha = 0.1;  // texture blend per reliable frame
  double appearance_shift_px = 8;
  double appearance_min_score = 0.6;
  double appearance_lost_score = 0.35;
  int appearance_min_pixels = 40;   // a view counts with this many known pixels
  int appearance_min_features = 4;  // a recovery's feature fit then needs this many features
  FaceTextureParams texture;
};

// A camera's colour-tracker view (seeds/color-tracking-multi-camera.txt: the best of the
// person's target models) for HeadPoseTracker::hintViews(). Any camera of the room, not only
// the tracker's: the face angle is taken to its centre.
struct ViewHint {
  cv::Vec3d camera_centre_m{0, 0, 0};
  std::string view;  // "front", "side" or "back"; another name says nothing
  double front_rho = std::numeric_limits<double>::quiet_NaN();  // smoothed; NaN: unknown
};

enum class HeadPoseStatus { kNoModel, kTracking, kLost, kBadInput };
const char* statusName(HeadPoseStatus status);

struct HeadPoseResult {
  HeadPoseStatus status = HeadPoseStatus::kNoModel;
  std::string error;       // kBadInput: what was wrong
  bool reliable = false;   // status == kTracking
  double reliability = 0;  // [0, 1]
  RigidTransform pose;     // head -> room (R columns: right, forward, up)
  cv::Vec3d position_m{0, 0, 0};
  cv::Vec3d forward{0, 1, 0};  // unit, room frame
  double yaw_deg = 0, pitch_deg = 0;
  std::vector<double> face_angle_deg;  // per camera
  std::array<double, kFeatureCount> feature_reliability{};
  int stereo_features = 0;  // features measured in >= 2 views
  int observations = 0;     // feature measurements over all views
  bool recovered = false;   // tracking resumed this frame through error recovery
  // kLost: why this frame has no reliable pose ("low reliability", "not recovered", "off the
  // colour trackers' head centre", "against the colour trackers' views", ...).
  std::string why_lost;
  double appearance = -1;                   // appearance score at the pose (-1: none)
  std::vector<FeaturePixels> projected_px;  // per camera: the fitted model's features
};

class HeadPoseTracker {
 public:
  explicit HeadPoseTracker(std::vector<CameraModel> cameras, TrackerParams params = {});

  // Starts tracking with this model at this pose (from acquisition).
  void setModel(FacialModel model, const RigidTransform& pose);
  bool hasModel() const { return has_model_; }
  const FacialModel& model() const { return model_; }
  // The colour trackers' head position (their ellipses' centres, triangulated) for the next
  // track() only; the head centre lies ModelParams::colour_centre_in_head_m behind it. The
  // fit is pulled towards that centre (hint_sigma_m), which keeps the depth right while a
  // single camera sees the face, a pose off it is not reliable (max_hint_offset_m), and a
  // recovery tries the head there (with one face-template view, or none). NaN is ignored
  // (returns false).
  bool hintPosition(const cv::Vec3d& colour_centre_m);
  // The colour trackers' views of this frame, for the next track() only (see
  // TrackerParams::view_front_max_deg). Hints with a non-finite centre or an unknown view
  // are dropped; returns how many are kept.
  int hintViews(const std::vector<ViewHint>& hints);
  // Whether `pose` agrees with the current view hints (true without any).
  bool agreesWithViews(const RigidTransform& pose) const;

  // frames[c] is camera c's image (CV_8UC3 BGR or CV_8UC1), at the calibrated size.
  HeadPoseResult track(const std::vector<cv::Mat>& frames);

  // Diagnostics: the features measured around `pose` in the frames of the last track()
  // (search half size radius_px) and the model fitted to them, as a result (kTracking when
  // the fit reaches reliability_threshold); the tracker's state is unchanged.
  HeadPoseResult probe(const RigidTransform& pose, double radius_px) const;

  int recoveries() const { return recoveries_; }
  int refinements() const { return refinements_; }  // model re-derivations from stereo
  bool lost() const { return lost_; }
  const std::vector<CameraModel>& cameras() const { return cameras_; }
  const TrackerParams& params() const { return params_; }

 private:
  struct Observation {
    int camera = 0;
    cv::Point2d px;
    double correlation = 0;
  };
  struct Measurement {
    std::array<std::vector<Observation>, kFeatureCount> obs;
  };
  struct Fit {
    RigidTransform pose;
    double reliability = 0;
    std::array<double, kFeatureCount> feature_reliability{};
    int stereo = 0, observations = 0;
    std::array<std::optional<cv::Vec3d>, kFeatureCount> triangulated;  // room frame
  };
  Measurement measure(const RigidTransform& predicted, double radius_px) const;
  Fit fit(const Measurement& m, const RigidTransform& predicted) const;
  std::optional<Fit> recover();
  void refreshTemplates(const RigidTransform& pose);
  // Accumulates a reliable fit's triangulated features; re-derives the model when due.
  void refineModel(const Fit& f);
  // Appearance score of `pose` over the cameras that see the face (-1: no view counts);
  // `shifted`, when given, gets the pose moved by the best 2-D shifts (triangulated).
  double appearanceScore(const RigidTransform& pose, double shift_px,
                         RigidTransform* shifted = nullptr);
  std::optional<RigidTransform> appearanceSearch(const std::vector<cv::Vec3d>& centres,
                                                 double& score);
  HeadPoseResult makeResult(const Fit& f, HeadPoseStatus status) const;
  // The template camera `camera` searches feature `feature` with at `pose` (own, warped,
  // or another camera's warped); empty when none.
  cv::Mat templateFor(int camera, int feature, const RigidTransform& pose) const;
  std::optional<cv::Point2d> searchFeature(int camera, const cv::Mat& T, const cv::Point2d& centre,
                                           double radius_px, const Line2d* epipolar,
                                           double& correlation) const;

  std::vector<CameraModel> cameras_;
  TrackerParams params_;
  FacialModel model_;
  bool has_model_ = false;
  bool lost_ = false;
  RigidTransform pose_;
  cv::Vec3d velocity_{0, 0, 0};          // m per frame
  cv::Vec3d angular_velocity_{0, 0, 0};  // rotation vector per frame (room frame)
  std::optional<cv::Vec3d> hint_;
  // The head centre the hint implies for a head turned by R (colour_centre_in_head_m).
  cv::Vec3d hintedCentre(const cv::Matx33d& R) const;
  // Whether the pose's head centre lies outside max_hint_offset_m around the hinted centre.
  bool offHint(const RigidTransform& pose) const;
  struct ViewRange {
    cv::Vec3d camera_centre_m;
    double min_deg, max_deg;
    double front_rho;  // NaN: unknown
  };
  std::vector<ViewRange> view_hints_;
  int recoveries_ = 0;
  int lost_frames_ = 0;                                // frames since the last reliable pose
  std::array<cv::Vec3d, kFeatureCount> refine_sum_{};  // head frame
  std::array<int, kFeatureCount> refine_count_{};
  int refine_frames_seen_ = 0;
  int refinements_ = 0;
  FaceTexture texture_;
  std::vector<cv::Mat> rays_;  // per camera, CV_32FC3, computed on first use
  std::vector<cv::Mat> gray_;
};

}  // namespace roomcast::headpose

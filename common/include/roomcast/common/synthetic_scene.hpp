#pragma once
// The synthetic classroom: a deterministic (seeded) renderer of a room seen by the room
// config's calibrated virtual cameras, with per-frame ground truth. A person walks along a
// path and turns their head (an ellipsoid with a face at the front, hair at the back and
// sides, on a body of another colour); a similar-looking distractor; a pillar that hides
// the head from some camera for a while; textured walls; per-camera colour gains; sensor
// noise. The hard room's features (scene: keys, README "The hard classroom") add photographs
// on the walls and floor, dark clutter, a look-alike who crosses, per-camera exposure and
// white balance, JPEG artefacts, motion blur, a path out of some views, perturbed extrinsics
// and clock offsets. Same seed, same frames, bit for bit. Pure computation, no threads; the
// only files are the texture photographs, read when the scene is built.
// Lifecycle: construct once from a room config and seed; render any (frame, camera) in any
// order; const methods may be called from several threads at once.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/room_config.hpp"

namespace roomcast {

// Ground truth of one camera for one frame.
struct CameraTruth {
  std::string camera_id;
  double x_px = 0, y_px = 0;    // projected head ellipse centre (distorted pixels)
  double hx_px = 0, hy_px = 0;  // half axes of the projected head ellipse
  double visible_fraction = 0;  // fraction of the head ellipse not occluded and in the image
  bool face_visible = false;    // the face is seen from the front (and not occluded)
  double face_angle_deg = 180;  // angle between the face's forward direction and the camera
  std::vector<cv::Point2d> face_points_px;  // projections of SceneTruth::face_points_m
};

// Ground truth of one frame.
struct SceneTruth {
  std::int64_t frame = 0;
  double time_s = 0;
  cv::Vec3d head_centre_m;  // room frame
  cv::Vec3d facing;         // unit vector the face looks along (room frame)
  double head_yaw_deg = 0;  // facing's azimuth in the room's x-y plane
  double head_pitch_deg = 0;
  // 3-D facial feature points in the room frame: left eye outer/inner corner, right eye
  // inner/outer corner, mouth left/right corner (the head-pose issue's features).
  std::vector<cv::Vec3d> face_points_m;
  std::vector<CameraTruth> cameras;  // in the room config's camera order
  std::string most_frontal_camera;   // smallest face angle among cameras that see the face;
                                     // empty when no camera sees it
};

class SyntheticScene {
 public:
  SyntheticScene(const RoomConfig& room, std::uint64_t seed);
  ~SyntheticScene();
  SyntheticScene(const SyntheticScene&) = delete;
  SyntheticScene& operator=(const SyntheticScene&) = delete;

  // The cameras as calibrated (what the editor and the evals use).
  const std::vector<CameraModel>& cameras() const;
  // The cameras as rendered: the calibrated ones moved and turned by scene.extrinsic_error_m
  // and extrinsic_error_deg (the same when both are 0). The truth's pixels are theirs.
  const std::vector<CameraModel>& renderedCameras() const;
  // Camera `camera_index`'s clock offset (s, within +-scene.clock_offset_frames / fps): its
  // frame k shows the scene at (k / fps) + offset while it is stamped k / fps. The truth of
  // that camera is of the moment its frame shows; SceneTruth's 3-D fields are of k / fps.
  double clockOffsetS(int camera_index) const;
  int cameraIndex(const std::string& id) const;  // -1 when unknown
  double fps() const;
  std::int64_t frameCount() const;  // scene.duration_s * fps; frames beyond loop the path

  // Renders camera `camera_index` at frame `frame` into `out` (CV_8UC3 BGR, image size of
  // the camera).
  void render(std::int64_t frame, int camera_index, cv::Mat& out) const;
  SceneTruth truth(std::int64_t frame) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One ground-truth frame as a JSON line (field names documented in the README).
std::string truthToJson(const SceneTruth& truth);
// Parses one line written by truthToJson (e.g. from groundtruth.jsonl). Throws
// nlohmann::json::exception on malformed input; unprojectable face points come back as NaN.
SceneTruth truthFromJson(const std::string& line);

}  // namespace roomcast

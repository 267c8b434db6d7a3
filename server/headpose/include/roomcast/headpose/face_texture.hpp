#pragma once
// The whole head's appearance on a generic head ellipsoid (beyond the seed's low-resolution
// face template): grey levels stored per (azimuth, elevation) texel of the ellipsoid in the
// head frame, learnt from every view while the pose is reliable, and rendered for any pose
// into any calibrated view. Error recovery compares such renderings with the image
// (normalized correlation over the known pixels), which tells headings apart where 7-pixel
// feature templates do not: at classroom distances a face is some 20 pixels wide, and a
// wrong heading finds "eye corners" in hair and nostrils with correlations of 0.6-0.8.
//
// Head frame as facial_model.hpp (x right, y forward, z up, origin at the head centre).
// Units: metres, degrees, distorted pixels. Plain data plus pure functions; not thread-safe
// for writing.

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/headpose/rigid_fit.hpp"

namespace roomcast::headpose {

struct FaceTextureParams {
  cv::Vec3d semi_axes_m{0.075, 0.095, 0.115};  // right, forward, up: an adult head
  double step_deg = 4;                         // texel spacing (about a pixel at 4 m)
  // Texels cover |azimuth| <= az_max_deg and this elevation range: the face, not the hair
  // around it (the hair looks alike at every heading and would let any heading score).
  double az_max_deg = 76;
  double el_min_deg = -64, el_max_deg = 40;
  double learn_max_angle_deg = 65;   // a texel is learnt where the surface faces the camera
  double render_max_angle_deg = 80;  // and rendered up to this (beyond: too foreshortened)
};

// A rendering of the head in one view: grey levels (CV_32F) and a mask (CV_8U, 255 where
// the texture is known) of the box `box` (image pixels).
struct HeadRendering {
  cv::Mat patch, mask;
  cv::Rect box;
  int known = 0;
};

class FaceTexture {
 public:
  explicit FaceTexture(FaceTextureParams params = {});
  void clear();
  bool empty() const { return learnt_ == 0; }
  int learntTexels() const { return learnt_; }
  const FaceTextureParams& params() const { return params_; }

  // Learns the texels camera `camera` sees well at `pose` from its grey image (CV_8U):
  // unknown texels take the value, known ones move by `alpha` towards it. Returns the
  // number of texels written.
  int learn(const cv::Mat& gray, const CameraModel& camera, const RigidTransform& pose,
            double alpha);

  // The head at `pose` as camera `camera` would see it; nullopt when it is behind the
  // camera or outside the image. `rays` (optional): precomputed unit world rays of the
  // image's pixels (CV_32FC3, image size), which saves undistorting every pixel.
  std::optional<HeadRendering> render(const CameraModel& camera, const RigidTransform& pose,
                                      const cv::Mat* rays = nullptr) const;

 private:
  cv::Vec3d texelPoint(int row, int col) const;  // head frame, on the ellipsoid
  FaceTextureParams params_;
  int rows_ = 0, cols_ = 0;
  cv::Mat value_;   // CV_32F
  cv::Mat weight_;  // CV_32F, 0 = unknown; else the cosine it was learnt at
  int learnt_ = 0;
};

// Unit world rays through every pixel of `camera` inside `region` (CV_32FC3 of the image
// size; pixels outside the region are zero).
cv::Mat pixelRays(const CameraModel& camera, const cv::Rect& region);

}  // namespace roomcast::headpose

#pragma once
// The geometry cue of a calibrated camera: a head hypothesis (x, y, hx) implies a depth
// (its size against the head radius range) and so a 3-D segment on the ray through (x, y).
// A hypothesis whose segment reaches no place a head can be (a head height over the room's
// floor area) is a chair, a ceiling patch or an image corner, whatever its colour: it loses
// weight by how far (m) the nearest allowed place is. Pure computation; cheap (a few dozen
// flops per sample).

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

// Where a head can be, in the calibration's world frame (z up, floor at z = 0).
struct HeadGeometry {
  cv::Vec2d head_height_m{0.8, 2.2};             // head centre height range
  cv::Vec2d head_radius_m{0.05, 0.2};            // radius a hypothesis's half width may stand for
  cv::Vec4d floor_area_m{-1e9, -1e9, 1e9, 1e9};  // x_min, y_min, x_max, y_max
  double softness_m = 0.05;  // log weight -(d / softness)^2 / 2 at a distance d outside
};

class GeometryPrior {
 public:
  GeometryPrior(CameraModel camera, HeadGeometry geometry);

  // 3-D distance (m) from the hypothesis's segment (the ray through its centre, at the
  // depths its half width allows) to the nearest place a head can be; 0 when it reaches one.
  // Non-finite or degenerate ellipses are infinitely far.
  double distanceM(const Ellipse& e) const;
  // Its log weight (<= 0).
  double logWeight(const Ellipse& e) const;
  const HeadGeometry& geometry() const { return geometry_; }
  const CameraModel& camera() const { return camera_; }

 private:
  CameraModel camera_;
  HeadGeometry geometry_;
  cv::Vec3d centre_;
  cv::Matx33d ray_;  // R^T K^-1: an ideal pixel to its world ray (camera z = 1)
  cv::Vec3d box_min_, box_max_;
};

}  // namespace roomcast::tracking

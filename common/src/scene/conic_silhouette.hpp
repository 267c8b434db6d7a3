#pragma once
// Silhouettes of ellipsoids seen by a calibrated camera, from projective geometry rather than
// by sampling: the image of an ellipsoid's dual quadric is its outline's dual conic, whose
// centre and axis-aligned tangents give the outline's exact bounding box in ideal pixels; with
// lens distortion the box is widened to hold the distorted outline. The scene uses them for
// the pixel rectangle each primitive is ray-cast over and for the head ellipse of the truth.
// Pure computation, no state: callable from any thread.

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "scene/primitive.hpp"

namespace roomcast::scene {

// The point transform that maps the unit sphere onto an ellipsoid (axes as columns).
cv::Matx44d ellipsoidTransform(const cv::Vec3d& centre, const cv::Matx33d& axes,
                               const cv::Vec3d& semi);

// Centre and axis-aligned half extents (ideal pixels) of the silhouette of the ellipsoid
// T(unit sphere). false when the ellipsoid is not entirely in front of the camera.
bool conicEllipse(const CameraModel& cam, const cv::Matx44d& T, cv::Point2d& centre,
                  cv::Point2d& half);

// Bounding box (distorted pixels) of the ellipsoid's silhouette.
bool conicBox(const CameraModel& cam, const cv::Matx44d& T, cv::Rect2d& box);

// Pixel rectangle (clipped to the image) that contains the primitive's projection: the
// exact bounding box of the silhouette conic of the ellipsoid, or of the two end spheres
// of a capsule (whose hull contains the capsule's projection). The whole image when a part
// is not in front of the camera.
cv::Rect primitiveRect(const CameraModel& cam, const Primitive& p);

}  // namespace roomcast::scene

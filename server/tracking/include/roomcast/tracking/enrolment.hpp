#pragma once
// Choosing enrolment frames from ground truth: for one camera of the synthetic classroom,
// the frames where that camera sees the head wholly and from the front, the side and the
// back (smallest |face angle - 0/90/180 deg|). Used by roomcast-enroll --groundtruth and by
// roomcast-eval track. Pure computation.

#include <cstdint>
#include <string>
#include <vector>

#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

struct EnrolmentFrame {
  std::string view;  // "front", "side" or "back"
  std::int64_t frame = 0;
  Ellipse ellipse;
  double face_angle_deg = 0;
};

// At most one frame per view; a view is left out when no frame is within 30 deg of it with
// the head at least `min_visible` visible and `min_axis_px` large.
std::vector<EnrolmentFrame> chooseEnrolmentFrames(const std::vector<SceneTruth>& truth,
                                                  int camera_index, double min_visible = 0.99,
                                                  double min_axis_px = 4.0);

}  // namespace roomcast::tracking

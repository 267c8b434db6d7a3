#pragma once
// Choosing enrolment frames from ground truth (the synthetic classroom's, or a
// groundtruth.jsonl it wrote): for one camera, the frames where that camera sees the head
// wholly and from the front, the side and the back (smallest |face angle - 0/90/180 deg|).
// The one rule behind roomcast-enroll --groundtruth and the evals that enrol from the truth.
// Pure computation.

#include <cstdint>
#include <string>
#include <vector>

#include "roomcast/common/synthetic_scene.hpp"

namespace roomcast {

struct EnrolmentFrame {
  std::string view;  // "front", "side" or "back"
  std::int64_t frame = 0;
  double x_px = 0, y_px = 0;    // the head ellipse's centre in that frame
  double hx_px = 0, hy_px = 0;  // ... and its half axes
  double face_angle_deg = 0;
};

// At most one frame per view; a view is left out when no frame is within 30 deg of it with
// the head at least `min_visible` visible and `min_axis_px` large.
std::vector<EnrolmentFrame> chooseEnrolmentFrames(const std::vector<SceneTruth>& truth,
                                                  int camera_index, double min_visible = 0.99,
                                                  double min_axis_px = 4.0);

}  // namespace roomcast

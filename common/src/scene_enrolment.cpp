#include "roomcast/common/scene_enrolment.hpp"

#include <cmath>

namespace roomcast {

std::vector<EnrolmentFrame> chooseEnrolmentFrames(const std::vector<SceneTruth>& truth,
                                                  int camera_index, double min_visible,
                                                  double min_axis_px) {
  struct Want {
    const char* view;
    double angle;
  };
  const Want wants[] = {{"front", 0.0}, {"side", 90.0}, {"back", 180.0}};
  std::vector<EnrolmentFrame> out;
  for (const Want& w : wants) {
    const CameraTruth* best = nullptr;
    std::int64_t best_frame = 0;
    double best_diff = 30.0;
    for (const auto& t : truth) {
      if (camera_index < 0 || camera_index >= static_cast<int>(t.cameras.size())) continue;
      const CameraTruth& c = t.cameras[camera_index];
      if (!(c.visible_fraction >= min_visible) || !(c.hx_px >= min_axis_px) ||
          !(c.hy_px >= min_axis_px) || !std::isfinite(c.x_px) || !std::isfinite(c.face_angle_deg))
        continue;
      const double diff = std::abs(c.face_angle_deg - w.angle);
      if (diff < best_diff) {
        best_diff = diff;
        best = &c;
        best_frame = t.frame;
      }
    }
    if (best)
      out.push_back({w.view, best_frame, best->x_px, best->y_px, best->hx_px, best->hy_px,
                     best->face_angle_deg});
  }
  return out;
}

}  // namespace roomcast

#pragma once
// The evals' enrolment from the synthetic classroom's ground truth: one camera's target
// models, made at the frames chooseEnrolmentFrames picks (common/scene_enrolment.hpp), in its
// order. A view whose ellipse gives no model is left out.
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/scene_enrolment.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/target_model.hpp"

namespace roomcast::eval {

struct EnrolledModel {
  EnrolmentFrame frame;
  tracking::TargetModel model;
};

inline std::vector<EnrolledModel> enrolFromTruth(const SyntheticScene& scene,
                                                 const std::vector<SceneTruth>& truth, int camera,
                                                 const tracking::HistogramLayout& layout) {
  std::vector<EnrolledModel> out;
  cv::Mat img;
  for (const EnrolmentFrame& ef : chooseEnrolmentFrames(truth, camera)) {
    scene.render(ef.frame, camera, img);
    tracking::TargetModel m;
    if (tracking::makeTargetModel(ef.view, img, {ef.x_px, ef.y_px, ef.hx_px, ef.hy_px}, layout, m))
      out.push_back({ef, std::move(m)});
  }
  return out;
}

inline std::vector<tracking::TargetModel> modelsOf(std::vector<EnrolledModel> enrolled) {
  std::vector<tracking::TargetModel> models;
  for (auto& e : enrolled) models.push_back(std::move(e.model));
  return models;
}

}  // namespace roomcast::eval

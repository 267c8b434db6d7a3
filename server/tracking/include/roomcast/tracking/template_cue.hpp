#pragma once
// TemplateCue: the tracker's grey-level layout cue (Tracker::Params::template_weight): one
// zero-mean unit-norm template of kTemplateCells^2 cells per model (view), compared with a
// sample's patch by normalized correlation. A view's template starts from the model's enrolled
// one (template_use_enrolled), else is taken the first time that view is best while tracking
// (from the initAround() ellipse on the frame it starts on, else from E[S], which colour alone
// placed), then adapted as t <- (1 - alpha) t + alpha p(E[S]) while it is best, tracking and
// its NCC is above template_adapt_min_ncc. Lifecycle: seed() with the models before scoring a
// frame, samplePatch() then patchNcc() per sample and model, update() once per frame after the
// estimate; clear() forgets every template. Pure computation, one thread.

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class TemplateCue {
 public:
  explicit TemplateCue(const Tracker::Params& params) : params_(params) {}

  bool enabled() const { return params_.template_weight > 0; }
  // Forget every template (a reset, or models of other views).
  void clear() { templates_.clear(); }
  // The next update() takes a view without a template from the initAround() ellipse.
  void takeFromInitNext(bool next) { take_from_init_ = next; }

  // One (possibly empty) template per model: an empty one starts from the model's enrolled
  // template when template_use_enrolled. Does nothing when they are already there.
  void seed(const std::vector<TargetModel>& models);
  bool anyTemplate() const;
  bool hasTemplate(std::size_t m) const { return !templates_[m].empty(); }
  const std::vector<float>& templateOf(std::size_t m) const { return templates_[m]; }

  // Takes the patch at `e` in `grey` (greyTemplate()); false for a flat or malformed one.
  // After seed().
  bool samplePatch(const cv::Mat& grey, const Ellipse& e) {
    return greyTemplate(grey, e, patch_.data());
  }
  // NCC of the last samplePatch() with model m's template (which must exist), [-1, 1].
  double patchNcc(std::size_t m) const { return ncc(templates_[m]); }

  // After the frame's estimate: takes or adapts the template of `best_model` from `grey` at
  // `estimate` (or at `init`, the first initAround() ellipse, on the frame takeFromInitNext()
  // asked for; nullptr: none). Returns the NCC of the estimate with that template (1 when it
  // was just taken, 0 when there is none).
  double update(const cv::Mat& grey, const std::vector<TargetModel>& models, int best_model,
                bool tracking, const Ellipse& estimate, const Ellipse* init);

 private:
  double ncc(const std::vector<float>& t) const {
    float d = 0.f;
    for (int i = 0; i < kTemplateSize; ++i) d += patch_[i] * t[i];
    return d;
  }

  Tracker::Params params_;
  std::vector<std::vector<float>> templates_;  // per model, empty until taken
  std::vector<float> patch_;                   // the last sampled patch
  bool take_from_init_ = false;
};

}  // namespace roomcast::tracking

#include "roomcast/tracking/template_cue.hpp"

namespace roomcast::tracking {

void TemplateCue::seed(const std::vector<TargetModel>& models) {
  patch_.resize(kTemplateSize);
  if (templates_.size() == models.size()) return;
  templates_.assign(models.size(), {});
  if (!params_.template_use_enrolled) return;
  for (std::size_t m = 0; m < models.size(); ++m)
    if (static_cast<int>(models[m].grey_template.size()) == kTemplateSize)
      templates_[m] = models[m].grey_template;
}

bool TemplateCue::anyTemplate() const {
  bool any = false;
  for (const auto& t : templates_) any = any || !t.empty();
  return any;
}

// One template per model (view): a turned head is another view, and the front template would
// pull the ellipse onto whatever still looks like a face (the neck). The next frame's samples
// use the template of this frame's best model.
double TemplateCue::update(const cv::Mat& grey, const std::vector<TargetModel>& models,
                           int best_model, bool tracking, const Ellipse& estimate,
                           const Ellipse* init) {
  if (!enabled() || best_model < 0) return 0.0;
  seed(models);
  std::vector<float>& t = templates_[best_model];
  const bool from_init = take_from_init_ && init;
  take_from_init_ = false;
  if (t.empty()) {
    if (!tracking && !from_init) return 0.0;
    t.resize(kTemplateSize);
    if (!greyTemplate(grey, from_init ? *init : estimate, t.data())) {
      t.clear();
      return 0.0;
    }
    return 1.0;
  }
  const double ncc_now = samplePatch(grey, estimate) ? ncc(t) : 0.0;
  const double a = params_.template_adapt_alpha;
  if (a <= 0 || !tracking || ncc_now <= params_.template_adapt_min_ncc) return ncc_now;
  // patch_ holds p(E[S]), unit norm: blend and normalise again.
  for (int i = 0; i < kTemplateSize; ++i)
    t[i] = static_cast<float>((1.0 - a) * t[i] + a * patch_[i]);
  normalizeTemplate(t.data(), kTemplateSize, 0.f);
  return ncc_now;
}

}  // namespace roomcast::tracking

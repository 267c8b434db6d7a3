#include "roomcast/tracking/target_model.hpp"

#include <cmath>
#include <numeric>
#include <set>

namespace roomcast::tracking {

bool makeTargetModel(const std::string& view, const cv::Mat& bgr, const Ellipse& ellipse,
                     const HistogramLayout& layout, TargetModel& out) {
  std::vector<float> hist = ellipseHistogram(bgr, ellipse, layout);
  if (hist.empty()) return false;
  out.view = view;
  out.layout = layout;
  out.histogram = std::move(hist);
  out.hx_px = ellipse.hx;
  out.hy_px = ellipse.hy;
  return true;
}

TargetModel averageModels(const std::vector<TargetModel>& models) {
  TargetModel out;
  if (models.empty()) return out;
  out.view = models.front().view;
  out.layout = models.front().layout;
  out.histogram.assign(out.layout.size(), 0.f);
  for (const auto& m : models) {
    for (std::size_t u = 0; u < out.histogram.size() && u < m.histogram.size(); ++u)
      out.histogram[u] += m.histogram[u];
    out.hx_px += m.hx_px / models.size();
    out.hy_px += m.hy_px / models.size();
  }
  const double sum = std::accumulate(out.histogram.begin(), out.histogram.end(), 0.0);
  if (sum > 0)
    for (float& v : out.histogram) v = static_cast<float>(v / sum);
  return out;
}

std::string checkModel(const TargetModel& model, const HistogramLayout& layout) {
  const std::string name = "target model '" + model.view + "'";
  if (model.view.empty()) return "a target model has no view name";
  if (!(model.layout == layout))
    return name + " has " + model.layout.describe() + " bins, the tracker uses " +
           layout.describe() + " (enrol again with the tracker's bins_per_channel and color_space)";
  if (static_cast<int>(model.histogram.size()) != layout.size())
    return name + " has " + std::to_string(model.histogram.size()) + " histogram values, " +
           layout.describe() + " needs " + std::to_string(layout.size());
  double sum = 0.0;
  for (float v : model.histogram) {
    if (!std::isfinite(v) || v < 0.f) return name + " has a negative or non-finite histogram value";
    sum += v;
  }
  if (std::abs(sum - 1.0) > 1e-3)
    return name + " histogram sums to " + std::to_string(sum) + ", expected 1";
  if (!std::isfinite(model.hx_px) || !std::isfinite(model.hy_px) || model.hx_px < 0 ||
      model.hy_px < 0)
    return name + " has invalid half axes";
  return "";
}

std::string checkModels(const std::vector<TargetModel>& models, const HistogramLayout& layout) {
  if (models.empty()) return "no target models";
  std::set<std::string> views;
  for (const auto& m : models) {
    if (std::string err = checkModel(m, layout); !err.empty()) return err;
    if (!views.insert(m.view).second) return "two target models have the view '" + m.view + "'";
  }
  return "";
}

}  // namespace roomcast::tracking

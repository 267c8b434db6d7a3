#include "roomcast/tracking/target_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <set>

#include <opencv2/imgproc.hpp>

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
  out.grey_template.clear();
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<float> t(kTemplateSize);
  if (greyTemplate(grey, ellipse, t.data())) out.grey_template = std::move(t);
  return true;
}

bool greyTemplate(const cv::Mat& grey, const Ellipse& e, float* out) {
  if (grey.empty() || grey.type() != CV_8UC1 || !wellFormed(e, 0.5)) return false;
  constexpr int kCells = kTemplateCells;
  int xs[2 * kCells], ys[2 * kCells];
  const double cw = e.hx / kCells, ch = e.hy / kCells;  // half a cell
  for (int j = 0; j < 2 * kCells; ++j) {
    xs[j] =
        std::clamp(static_cast<int>(std::lround(e.x - e.hx + (j + 0.5) * cw)), 0, grey.cols - 1);
    ys[j] =
        std::clamp(static_cast<int>(std::lround(e.y - e.hy + (j + 0.5) * ch)), 0, grey.rows - 1);
  }
  for (int r = 0; r < kCells; ++r) {
    const std::uint8_t* a = grey.ptr<std::uint8_t>(ys[2 * r]);
    const std::uint8_t* b = grey.ptr<std::uint8_t>(ys[2 * r + 1]);
    for (int c = 0; c < kCells; ++c) {
      const int x0 = xs[2 * c], x1 = xs[2 * c + 1];
      const float v = static_cast<float>(a[x0] + a[x1] + b[x0] + b[x1]);
      out[r * kCells + c] = v;
    }
  }
  // Flat: a standard deviation below one grey level (4 in units of four reads).
  return normalizeTemplate(out, kTemplateSize, 16.f * kTemplateSize);
}

bool normalizeTemplate(float* t, int n, float min_sum_sq) {
  float sum = 0.f;
  for (int i = 0; i < n; ++i) sum += t[i];
  const float mean = sum / static_cast<float>(n);
  float ss = 0.f;
  for (int i = 0; i < n; ++i) {
    t[i] -= mean;
    ss += t[i] * t[i];
  }
  if (!(ss >= min_sum_sq) || ss <= 0.f) return false;
  const float inv = 1.f / std::sqrt(ss);
  for (int i = 0; i < n; ++i) t[i] *= inv;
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
  // The templates that exist, summed, zero-mean and unit-norm again.
  std::vector<float> t(kTemplateSize, 0.f);
  bool any = false;
  for (const auto& m : models) {
    if (static_cast<int>(m.grey_template.size()) != kTemplateSize) continue;
    for (int i = 0; i < kTemplateSize; ++i) t[i] += m.grey_template[i];
    any = true;
  }
  if (any && normalizeTemplate(t.data(), kTemplateSize, 1e-12f)) out.grey_template = std::move(t);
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
  if (!model.grey_template.empty()) {
    if (static_cast<int>(model.grey_template.size()) != kTemplateSize)
      return name + " has " + std::to_string(model.grey_template.size()) +
             " grey template values, expected " + std::to_string(kTemplateSize);
    for (float v : model.grey_template)
      if (!std::isfinite(v)) return name + " has a non-finite grey template value";
  }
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

#include "roomcast/tracking/search_proposal.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

void SearchProposal::build(const cv::Mat& bgr, const std::vector<TargetModel>& models,
                           cv::Size2d head_axes, int step_px) {
  ready_ = false;
  const int d = std::max(1, step_px);
  const cv::Size cells(bgr.cols / d, bgr.rows / d);
  if (cells.width < 1 || cells.height < 1) return;
  cv::resize(bgr, small_, cells, 0, 0, cv::INTER_NEAREST);
  indexer_.compute(small_, small_bins_);
  const int nb = indexer_.layout().size();
  image_hist_.assign(nb, 0.f);
  const int total = cells.area();
  for (int r = 0; r < cells.height; ++r) {
    const std::uint16_t* row = small_bins_.ptr<std::uint16_t>(r);
    for (int c = 0; c < cells.width; ++c) image_hist_[row[c]] += 1.f;
  }
  ratio_.assign(nb, 0.f);
  for (int u = 0; u < nb; ++u) {
    if (image_hist_[u] <= 0.f) continue;
    const float h = image_hist_[u] / static_cast<float>(total);
    float best = 0.f;
    for (const auto& m : models) best = std::max(best, m.histogram[u] / h);
    ratio_[u] = std::min(1.f, best);
  }
  map_.create(cells, CV_32FC1);
  for (int r = 0; r < cells.height; ++r) {
    const std::uint16_t* row = small_bins_.ptr<std::uint16_t>(r);
    float* out = map_.ptr<float>(r);
    for (int c = 0; c < cells.width; ++c) out[c] = ratio_[row[c]];
  }
  const int kx = std::max(1, static_cast<int>(std::lround(head_axes.width / d))) * 2 + 1;
  const int ky = std::max(1, static_cast<int>(std::lround(head_axes.height / d))) * 2 + 1;
  cv::boxFilter(map_, surround_, CV_32F, cv::Size(3 * kx, 3 * ky), cv::Point(-1, -1), true,
                cv::BORDER_REPLICATE);
  cv::boxFilter(map_, map_, CV_32F, cv::Size(kx, ky), cv::Point(-1, -1), true,
                cv::BORDER_REPLICATE);
  map_ -= surround_;
  cdf_.resize(static_cast<std::size_t>(total));
  double acc = 0;
  for (int r = 0, k = 0; r < cells.height; ++r) {
    const float* row = map_.ptr<float>(r);
    for (int c = 0; c < cells.width; ++c, ++k) {
      const double v = std::max(0.f, row[c]);
      acc += v * v;
      cdf_[k] = acc;
    }
  }
  cells_ = cells;
  step_px_ = d;
  ready_ = acc > 0;
}

cv::Point2d SearchProposal::draw(cv::RNG& rng) const {
  const double u = rng.uniform(0.0, cdf_.back());
  const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
  const int k = static_cast<int>(
      std::min<std::ptrdiff_t>(it - cdf_.begin(), static_cast<std::ptrdiff_t>(cdf_.size()) - 1));
  const double x = (k % cells_.width + rng.uniform(0.0, 1.0)) * step_px_;
  const double y = (k / cells_.width + rng.uniform(0.0, 1.0)) * step_px_;
  return {x, y};
}

}  // namespace roomcast::tracking

#include "roomcast/tracking/background_model.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace roomcast::tracking {

BackgroundModel::BackgroundModel(const Tracker::Params& params)
    : params_(params),
      ring_scale_(params.surround_weight > 0 || params.surround_background_weight > 0
                      ? params.surround_scale
                      : 0.0) {}

void BackgroundModel::setModels(const std::vector<TargetModel>& models) {
  const bool keep_weights = mu_.size() == models.size() && !sqrt_bg_.empty();
  if (mu_.size() != models.size()) resetStatistics(models.size());
  resetHistogram(models, keep_weights);
}

void BackgroundModel::resetStatistics(std::size_t num_models) {
  frames_done_ = 0;
  bg_rho_.assign(num_models, {});
  mu_.assign(num_models, 0.0);
  sd_.assign(num_models, 0.0);
  threshold_.assign(num_models, 0.0);
  ring_base_.assign(num_models, 0.0);
}

void BackgroundModel::resetHistogram(const std::vector<TargetModel>& models, bool keep) {
  if (!keep) {
    sqrt_bg_.clear();
    bg_v_.assign(static_cast<std::size_t>(params_.layout.size()), 1.f);
    weighted_ = false;
  }
  wq_.assign(models.size(), {});
  if (weighted_)
    for (std::size_t m = 0; m < models.size(); ++m)
      wq_[m] = weightedSqrtHistogram(models[m].histogram, bg_v_);
}

void BackgroundModel::modelChanged(std::size_t m, const std::vector<float>& histogram) {
  if (weighted_) wq_[m] = weightedSqrtHistogram(histogram, bg_v_);
}

void BackgroundModel::measure(const cv::Mat& bins, EllipseHistogram& hist,
                              const std::vector<TargetModel>& models,
                              const std::vector<std::vector<float>>& sqrt_q,
                              const std::vector<Ellipse>& known, cv::Size2d axes) {
  const bool first = frames_done_ == 0;
  measureStatistics(bins, hist, sqrt_q, known, axes);
  measureRingBase(bins, hist, sqrt_q, known);
  if (first) measureHistogram(bins, hist, models, known);
}

// mu and sigma of rho over a grid of background ellipses, away from known positions. The
// threshold is mu + k sigma (the paper), but at least appearance_min_rho: mu + 2 sigma is a
// 95 % test for a sample at a random place, and a searching filter does not stay at random
// places, it settles on the background patch most like the target.
void BackgroundModel::measureStatistics(const cv::Mat& bins, EllipseHistogram& hist,
                                        const std::vector<std::vector<float>>& sqrt_q,
                                        const std::vector<Ellipse>& known, cv::Size2d axes) {
  if (!known.empty()) axes = {known[0].hx, known[0].hy};
  const double step = std::max(2.0, 0.75 * std::min(axes.width, axes.height));
  const std::size_t models = sqrt_q.size();
  std::vector<double> rho(models);
  bg_rho_.resize(models);
  for (double y = axes.height; y + axes.height <= bins.rows; y += step)
    for (double x = axes.width; x + axes.width <= bins.cols; x += step) {
      bool near = false;
      for (const auto& e : known)
        near = near || (std::abs(x - e.x) < 2 * e.hx && std::abs(y - e.y) < 2 * e.hy);
      if (near) continue;
      modelRhos(hist, bins, {x, y, axes.width, axes.height}, sqrt_q, params_.min_visible_fraction,
                rho);
      for (std::size_t m = 0; m < models; ++m) bg_rho_[m].push_back(rho[m]);
    }
  ++frames_done_;
  for (std::size_t m = 0; m < models; ++m) {
    const auto& v = bg_rho_[m];
    if (v.empty()) continue;  // image too small for one background ellipse
    const double mu = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    double sum2 = 0;
    for (double r : v) sum2 += (r - mu) * (r - mu);
    mu_[m] = mu;
    sd_[m] = std::sqrt(sum2 / v.size());
    threshold_[m] =
        std::max(params_.appearance_min_rho, mu_[m] + params_.appearance_k_sigma * sd_[m]);
  }
}

// The ring of a known target (initAround) holds some target colour of its own (long hair below
// a face, the corners of a walking body): the surround term charges only ring rho above that
// level, per model the highest over the given ellipses. 0 without initAround.
void BackgroundModel::measureRingBase(const cv::Mat& bins, EllipseHistogram& hist,
                                      const std::vector<std::vector<float>>& sqrt_q,
                                      const std::vector<Ellipse>& known) {
  if (!ring_base_pending_) return;  // only on the frame initAround() starts on
  ring_base_pending_ = false;
  ring_base_.assign(sqrt_q.size(), 0.0);
  if (known.empty() || ring_scale_ <= 0) return;
  for (const auto& e : known) {
    if (hist.compute(bins, e, ring_scale_) < params_.min_visible_fraction) continue;
    for (std::size_t m = 0; m < sqrt_q.size(); ++m)
      ring_base_[m] = std::max(ring_base_[m], hist.ringBhattacharyya(sqrt_q[m]));
  }
}

// The background histogram (for surround_background_weight) and the CBWH weights, from the
// surround of the known ellipse(s), or the whole frame.
void BackgroundModel::measureHistogram(const cv::Mat& bins, EllipseHistogram& hist,
                                       const std::vector<TargetModel>& models,
                                       const std::vector<Ellipse>& known) {
  if ((params_.background_weighting <= 0 && params_.surround_background_weight <= 0) ||
      models.empty())
    return;
  const int nb = params_.layout.size();
  std::vector<float> o(static_cast<std::size_t>(nb), 0.f);
  if (!known.empty()) {
    for (const auto& e : known) {
      hist.compute(bins, e, std::max(1.05, params_.background_scale));
      hist.ringNormalized(scratch_);
      for (int u = 0; u < nb; ++u) o[u] += scratch_[u];
    }
  } else {
    for (int r = 0; r < bins.rows; r += 2) {
      const std::uint16_t* row = bins.ptr<std::uint16_t>(r);
      for (int c = 0; c < bins.cols; c += 2)
        if (row[c] < nb) o[row[c]] += 1.f;
    }
  }
  double total = 0;
  for (float x : o) total += x;
  if (total > 0) {
    for (auto& x : o) x = static_cast<float>(x / total);
    sqrt_bg_ = sqrtHistogram(o);
  }
  if (params_.background_weighting <= 0) return;
  bg_v_ = backgroundWeights(o, nb, params_.background_weighting);
  weighted_ = true;
  resetHistogram(models, true);
}

}  // namespace roomcast::tracking

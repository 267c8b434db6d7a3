#include "roomcast/tracking/sample_clusterer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace roomcast::tracking {

void SampleClusterer::cluster(const std::vector<EllipseState>& samples,
                              const std::vector<double>& weights, int max_clusters,
                              std::vector<Hypothesis>& out) {
  out.clear();
  if (max_clusters <= 0) return;
  const int n = static_cast<int>(samples.size());
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  std::sort(order_.begin(), order_.end(), [&](int a, int b) { return weights[a] > weights[b]; });
  clusters_.clear();
  for (int i : order_) {
    const EllipseState& s = samples[i];
    const double w = weights[i];
    Cluster* into = nullptr;
    for (auto& c : clusters_)
      if (std::abs(s.x - c.seed_x) < c.seed_hx && std::abs(s.y - c.seed_y) < c.seed_hy) {
        into = &c;
        break;
      }
    if (!into) {
      if (clusters_.size() >= kMaxClusters) continue;
      clusters_.push_back({s.x, s.y, s.hx, s.hy, 0, 0, 0, 0, 0});
      into = &clusters_.back();
    }
    into->w += w;
    into->x += w * s.x;
    into->y += w * s.y;
    into->hx += w * s.hx;
    into->hy += w * s.hy;
  }
  std::sort(clusters_.begin(), clusters_.end(),
            [](const Cluster& a, const Cluster& b) { return a.w > b.w; });
  const std::size_t k = std::min<std::size_t>(clusters_.size(), max_clusters);
  for (std::size_t j = 0; j < k; ++j) {
    const Cluster& c = clusters_[j];
    if (c.w <= 0) break;
    out.push_back({c.x / c.w, c.y / c.w, c.hx / c.w, c.hy / c.w, c.w, 0});
  }
}

}  // namespace roomcast::tracking

#pragma once
// SampleClusterer: the tracker's weighted samples grouped into hypotheses (TrackResult::
// hypotheses), greedily, heaviest sample first: a sample joins the first cluster whose seed (the
// sample that started it) lies within the seed's half axes, else it starts a cluster, at most
// kMaxClusters of them (a sample that fits none after that is left out). A cluster's position
// and axes are the weighted means of its samples, its weight their summed weight. Lifecycle:
// construct once, cluster() per frame; it keeps its scratch between calls, so it does not
// allocate in steady state. Pure computation, one thread.

#include <cstddef>
#include <vector>

#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class SampleClusterer {
 public:
  static constexpr std::size_t kMaxClusters = 16;

  // The heaviest `max_clusters` clusters of positive weight, heaviest first, into `out` (rho
  // left 0: the caller scores them). `weights` has one entry per sample.
  void cluster(const std::vector<EllipseState>& samples, const std::vector<double>& weights,
               int max_clusters, std::vector<Hypothesis>& out);

 private:
  struct Cluster {
    double seed_x, seed_y, seed_hx, seed_hy;
    double w, x, y, hx, hy;  // sums of w_i and w_i s_i
  };
  std::vector<int> order_;
  std::vector<Cluster> clusters_;
};

}  // namespace roomcast::tracking

#pragma once
// Feature selection of the handheld motion engine (Lam & Wong): a block worth tracking has a
// high variance and is not on an edge. Candidates are grid x grid blocks (15 x 15 by default)
// whose centres cover a window_px x window_px window (26 x 26 in 54 x 54) around a point,
// visited in a spiral from that point so a block near the centre is preferred; the first
// candidate that meets the criteria is taken and the search stops there.
//
// A candidate is rejected as "on an edge" when the SSD between the block and the same block
// shifted by edge_shift_px in any of the 4 directions is small: an edge looks the same when
// moved along itself, so block matching could not tell those positions apart. "Small" is
// below edge_min_ssd_per_px per pixel, or below edge_min_ratio times the largest of the 4.
//
// Lifecycle: construct with Params (the spiral order is built once), then select() per use.
// select() keeps scratch images: not thread-safe, one selector per thread.
#include <cstdint>
#include <vector>

#include "roomcast/motion/grey_image.hpp"

namespace roomcast::motion {

struct FeatureParams {
  int block_px = 15;                  // candidate block side
  int window_px = 54;                 // side of the window the candidate centres cover
  int grid = 26;                      // candidates per side of the window
  double min_variance = 100.0;        // 8-bit levels^2
  int edge_shift_px = 1;              // the 4-neighbour shift of the edge test
  double edge_min_ssd_per_px = 25.0;  // each neighbour SSD / pixel at least this (levels^2)
  double edge_min_ratio = 0.2;        // smallest neighbour SSD >= this * largest
};

struct Feature {
  bool found = false;            // a candidate inside `allowed` exists
  bool strong = false;           // it meets every criterion (else: the best fallback)
  Point centre;                  // block centre, image pixels
  double variance = 0.0;         // levels^2
  double edge_ssd_per_px = 0.0;  // smallest of the 4 neighbour SSDs, per pixel
  int visited = 0;               // candidates examined before stopping
};

class FeatureSelector {
 public:
  explicit FeatureSelector(FeatureParams params = {});

  // Selects around `around`. Candidate centres must lie inside `allowed` (so the tracking
  // block and its search window fit in the frame).
  Feature select(const GreyImage& gray, Point around, Rect allowed);

  // The 4-neighbour edge measure of the block_px block centred at `centre`: the smallest and
  // largest neighbour SSD per pixel. Returns false when a shifted block leaves the image.
  bool edgeMeasure(const GreyImage& gray, Point centre, double& min_per_px,
                   double& max_per_px) const;

  const FeatureParams& params() const { return params_; }

 private:
  FeatureParams params_;
  std::vector<int> offsets_;   // centre offsets along one axis, grid entries
  std::vector<Point> spiral_;  // grid indices in visiting order
  bool passesEdgeTest(const GreyImage& gray, Point centre, double& min_per_px) const;

  std::vector<std::int64_t> sum_, sqsum_;  // integral images of the candidate area
};

}  // namespace roomcast::motion

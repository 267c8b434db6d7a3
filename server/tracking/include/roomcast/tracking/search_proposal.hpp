#pragma once
// SearchProposal: where the tracker's search samples go when they do not go uniformly over the
// image. The frame on a grid of cells of step_px, each cell's colour bin given the weight
// min(1, q_u / h_u) (Swain & Ballard's ratio histogram: colours frequent in a model and rare in
// this frame), best over the models, averaged over a head-sized window minus the mean over a
// window three times as large (head-sized blobs, not large areas of a similar colour such as a
// wooden floor), clipped at 0 and squared: draw() picks a cell with that probability, and a
// point within it. Lifecycle: build() on a frame (again when the frame or the head size has
// changed enough), draw() while ready(); clear() forgets the map. Pure computation, one thread.

#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/target_model.hpp"

namespace roomcast::tracking {

class SearchProposal {
 public:
  explicit SearchProposal(const HistogramLayout& layout) : indexer_(layout) {}

  // The map of `bgr` (CV_8UC3) for heads of half axes `head_axes` px, on cells of `step_px`
  // (at least 1). Not ready() afterwards when the frame is smaller than one cell or no cell
  // scores above 0 (nothing in the frame stands out with the models' colours).
  void build(const cv::Mat& bgr, const std::vector<TargetModel>& models, cv::Size2d head_axes,
             int step_px);
  bool ready() const { return ready_; }
  void clear() { ready_ = false; }

  // A point drawn from the map (requires ready()): a cell with probability proportional to its
  // score, then uniform within it; three draws from `rng` (the cell, x, y).
  cv::Point2d draw(cv::RNG& rng) const;

  // The score of each cell (CV_32FC1, the grid's size; > 0 where draw() may land) of the last
  // build().
  const cv::Mat& map() const { return map_; }

 private:
  BinIndexer indexer_;
  cv::Mat small_, small_bins_, map_, surround_;
  std::vector<float> image_hist_, ratio_;
  std::vector<double> cdf_;  // cumulative score, cell by cell row by row
  cv::Size cells_;
  int step_px_ = 1;
  bool ready_ = false;
};

}  // namespace roomcast::tracking

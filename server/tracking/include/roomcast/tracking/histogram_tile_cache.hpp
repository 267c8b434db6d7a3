#pragma once
// HistogramTileCache: the tracker's per-frame image of colour-bin indices (BinIndexer), and of
// grey levels for the template cue, converted only where some sample looks. The frame is cut
// into kTile x kTile tiles; mark() marks every tile a box touches, convertMarked() converts
// each run of marked tiles in a tile row once, so the cost follows the area the samples cover,
// not the frame size. A tile is converted at most once per frame; tiles nobody marked hold
// whatever an earlier frame left there. Lifecycle: per frame either convertAll() (the whole
// frame, while the background is measured) or begin(), mark() for every sample and
// convertMarked(); then cover() for any further ellipse to score on this frame. Pure
// computation, one thread.

#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

class HistogramTileCache {
 public:
  static constexpr int kTile = 16;  // px

  explicit HistogramTileCache(const HistogramLayout& layout) : indexer_(layout) {}

  // Converts the whole of `bgr` (CV_8UC3), bins and, with `grey`, grey levels.
  void convertAll(const cv::Mat& bgr, bool grey);
  // Starts a frame of `bgr`'s size with no tile converted (bins and, with `grey`, grey levels
  // allocated, their old content kept).
  void begin(const cv::Mat& bgr, bool grey);
  // Marks every tile that the box x +- k hx, y +- k hy (clipped to the frame) touches and
  // that is not converted yet.
  void mark(const Ellipse& e, double k);
  // Converts the marked tiles of `bgr` (the frame given to begin()).
  void convertMarked(const cv::Mat& bgr);
  // The tiles under the box x +- k hx, y +- k hy that are not converted yet, converted now
  // (nothing before the first frame or for a malformed ellipse).
  void cover(const cv::Mat& bgr, const Ellipse& e, double k);

  const cv::Mat& bins() const { return bins_; }  // CV_16UC1, the frame's size
  const cv::Mat& grey() const { return grey_; }  // CV_8UC1 (with `grey`)
  // Whether tile (tx, ty) has been converted on this frame (for tests).
  bool converted(int tx, int ty) const;

 private:
  int tilesAcross() const { return (size_.width + kTile - 1) / kTile; }
  int tilesDown() const { return (size_.height + kTile - 1) / kTile; }

  enum : char { kUntouched = 0, kMarked = 1, kConverted = 2 };

  BinIndexer indexer_;
  cv::Mat bins_, grey_;
  cv::Size size_;
  bool with_grey_ = false;
  std::vector<char> tiles_;  // one per tile, row by row
};

}  // namespace roomcast::tracking

#include "roomcast/tracking/histogram_tile_cache.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

void HistogramTileCache::convertAll(const cv::Mat& bgr, bool grey) {
  size_ = bgr.size();
  with_grey_ = grey;
  indexer_.compute(bgr, cv::Rect(0, 0, size_.width, size_.height), bins_);
  if (grey) cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
  tiles_.assign(static_cast<std::size_t>(tilesAcross()) * tilesDown(), kConverted);
}

void HistogramTileCache::begin(const cv::Mat& bgr, bool grey) {
  size_ = bgr.size();
  with_grey_ = grey;
  bins_.create(size_, CV_16UC1);
  if (grey) grey_.create(size_, CV_8UC1);
  tiles_.assign(static_cast<std::size_t>(tilesAcross()) * tilesDown(), kUntouched);
}

void HistogramTileCache::mark(const Ellipse& e, double k) {
  const int tw = tilesAcross();
  const int x0 = std::clamp(static_cast<int>(std::floor(e.x - k * e.hx)), 0, size_.width - 1);
  const int x1 = std::clamp(static_cast<int>(std::ceil(e.x + k * e.hx)), 0, size_.width - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(e.y - k * e.hy)), 0, size_.height - 1);
  const int y1 = std::clamp(static_cast<int>(std::ceil(e.y + k * e.hy)), 0, size_.height - 1);
  for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
    for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
      char& t = tiles_[ty * tw + tx];
      if (t == kUntouched) t = kMarked;
    }
}

void HistogramTileCache::convertMarked(const cv::Mat& bgr) {
  const int tw = tilesAcross(), th = tilesDown();
  for (int ty = 0; ty < th; ++ty)
    for (int tx = 0; tx < tw;) {
      if (tiles_[ty * tw + tx] != kMarked) {
        ++tx;
        continue;
      }
      int end = tx;
      while (end < tw && tiles_[ty * tw + end] == kMarked) tiles_[ty * tw + end++] = kConverted;
      const cv::Rect roi =
          cv::Rect(tx * kTile, ty * kTile, (end - tx) * kTile, kTile) & cv::Rect({}, size_);
      indexer_.compute(bgr, roi, bins_);
      if (with_grey_) {
        cv::Mat out = grey_(roi);
        cv::cvtColor(bgr(roi), out, cv::COLOR_BGR2GRAY);
      }
      tx = end;
    }
}

void HistogramTileCache::cover(const cv::Mat& bgr, const Ellipse& e, double k) {
  if (tiles_.empty() || !wellFormed(e, 0.5)) return;
  mark(e, k);
  convertMarked(bgr);
}

bool HistogramTileCache::converted(int tx, int ty) const {
  if (tx < 0 || ty < 0 || tx >= tilesAcross() || ty >= tilesDown() || tiles_.empty()) return false;
  return tiles_[ty * tilesAcross() + tx] == kConverted;
}

}  // namespace roomcast::tracking

#pragma once
// Statistics the evals share: percentiles and medians of samples, and box overlap.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast::eval {

// The p-th percentile (0-100) of `v`: the sample at the nearest rank p/100 (n - 1) of the
// sorted samples; `empty` when there are none.
inline double percentile(std::vector<double> v, double p, double empty = -1) {
  if (v.empty()) return empty;
  std::sort(v.begin(), v.end());
  const auto k =
      static_cast<std::size_t>(std::lround(p / 100.0 * static_cast<double>(v.size() - 1)));
  return v[std::min(k, v.size() - 1)];
}

// The median of `v`: the middle sample, or the mean of the two middle ones; `empty` when
// there are none.
inline double median(std::vector<double> v, double empty = -1) {
  if (v.empty()) return empty;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Intersection over union of two boxes; 0 when both are empty.
template <class T>
double iou(const cv::Rect_<T>& a, const cv::Rect_<T>& b) {
  const double inter = static_cast<double>((a & b).area());
  const double uni = static_cast<double>(a.area()) + static_cast<double>(b.area()) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

}  // namespace roomcast::eval

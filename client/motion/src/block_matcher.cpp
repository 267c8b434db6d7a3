#include "roomcast/motion/block_matcher.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::motion {

SearchWindow clipWindow(SearchWindow w, cv::Size image, cv::Point origin, int block_px) {
  w.min_dx = std::max(w.min_dx, -origin.x);
  w.max_dx = std::min(w.max_dx, image.width - block_px - origin.x);
  w.min_dy = std::max(w.min_dy, -origin.y);
  w.max_dy = std::min(w.max_dy, image.height - block_px - origin.y);
  return w;
}

std::uint32_t blockSsd(const cv::Mat& tmpl, const cv::Mat& image, cv::Point at) {
  const int b = tmpl.rows;
  std::uint32_t ssd = 0;
  for (int r = 0; r < b; ++r) {
    const std::uint8_t* t = tmpl.ptr<std::uint8_t>(r);
    const std::uint8_t* c = image.ptr<std::uint8_t>(at.y + r) + at.x;
    std::uint32_t row = 0;
    for (int x = 0; x < b; ++x) {
      const int d = int{t[x]} - int{c[x]};
      row += static_cast<std::uint32_t>(d * d);
    }
    ssd += row;
  }
  return ssd;
}

BlockMatch exhaustiveSearch(const cv::Mat& tmpl, const cv::Mat& image, cv::Point origin,
                            SearchWindow window) {
  const SearchWindow w = clipWindow(window, image.size(), origin, tmpl.rows);
  BlockMatch best;
  if (w.empty()) return best;
  for (int dy = w.min_dy; dy <= w.max_dy; ++dy) {
    for (int dx = w.min_dx; dx <= w.max_dx; ++dx) {
      const cv::Point v{dx, dy};
      const std::uint32_t ssd = blockSsd(tmpl, image, origin + v);
      if (!best.valid || isBetter(ssd, v, best.ssd, best.v)) best = {true, v, ssd};
    }
  }
  return best;
}

double parabolaOffset(double sm, double s0, double sp) {
  const double curvature = sm - 2.0 * s0 + sp;
  if (!(curvature > 0.0)) return 0.0;
  return std::clamp(0.5 * (sm - sp) / curvature, -0.5, 0.5);
}

void FastBlockMatcher::prepareTemplate(const cv::Mat& tmpl) {
  const int b = tmpl.rows;
  block_px_ = b;
  t_rows_.assign(b, 0);
  t_cols_.assign(b, 0);
  t_sum_ = 0;
  for (int r = 0; r < b; ++r) {
    const std::uint8_t* t = tmpl.ptr<std::uint8_t>(r);
    for (int x = 0; x < b; ++x) {
      t_rows_[r] += t[x];
      t_cols_[x] += t[x];
    }
    t_sum_ += t_rows_[r];
  }
}

// Builds, for the area of the current frame that the window's candidates cover, the sums of
// every B-pixel row segment, every B-pixel column segment and every B x B block, each as a
// difference of two entries of a prefix sum (a one-dimensional integral image along rows,
// along columns, and of the row segments down the columns: together a summed-area table).
void FastBlockMatcher::prepareArea(const cv::Mat& image, cv::Rect area, int b) {
  nx_ = area.width - b + 1;
  ny_ = area.height - b + 1;
  const int aw = area.width, ah = area.height;
  row_seg_.resize(static_cast<std::size_t>(ah) * nx_);
  col_seg_.resize(static_cast<std::size_t>(ny_) * aw);
  blk_sum_.resize(static_cast<std::size_t>(ny_) * nx_);
  prefix_.resize(static_cast<std::size_t>(std::max(aw, ah) + 1) * std::max(aw, 1));

  // Row prefix sums -> row segments.
  std::int32_t* p = prefix_.data();
  for (int y = 0; y < ah; ++y) {
    const std::uint8_t* src = image.ptr<std::uint8_t>(area.y + y) + area.x;
    p[0] = 0;
    for (int x = 0; x < aw; ++x) p[x + 1] = p[x] + src[x];
    std::int32_t* seg = row_seg_.data() + static_cast<std::size_t>(y) * nx_;
    for (int x = 0; x < nx_; ++x) seg[x] = p[x + b] - p[x];
  }
  // Column prefix sums (all columns at once, one row of the prefix per image row).
  std::int32_t* cp = prefix_.data();  // (ah + 1) x aw
  std::fill(cp, cp + aw, 0);
  for (int y = 0; y < ah; ++y) {
    const std::uint8_t* src = image.ptr<std::uint8_t>(area.y + y) + area.x;
    const std::int32_t* above = cp + static_cast<std::size_t>(y) * aw;
    std::int32_t* cur = cp + static_cast<std::size_t>(y + 1) * aw;
    for (int x = 0; x < aw; ++x) cur[x] = above[x] + src[x];
  }
  for (int y = 0; y < ny_; ++y) {
    const std::int32_t* top = cp + static_cast<std::size_t>(y) * aw;
    const std::int32_t* bottom = cp + static_cast<std::size_t>(y + b) * aw;
    std::int32_t* seg = col_seg_.data() + static_cast<std::size_t>(y) * aw;
    for (int x = 0; x < aw; ++x) seg[x] = bottom[x] - top[x];
  }
  // Block sums: column prefix of the row segments (reuses the prefix buffer, nx wide).
  std::int32_t* bp = prefix_.data();  // (ah + 1) x nx
  std::fill(bp, bp + nx_, 0);
  for (int y = 0; y < ah; ++y) {
    const std::int32_t* seg = row_seg_.data() + static_cast<std::size_t>(y) * nx_;
    const std::int32_t* above = bp + static_cast<std::size_t>(y) * nx_;
    std::int32_t* cur = bp + static_cast<std::size_t>(y + 1) * nx_;
    for (int x = 0; x < nx_; ++x) cur[x] = above[x] + seg[x];
  }
  for (int y = 0; y < ny_; ++y) {
    const std::int32_t* top = bp + static_cast<std::size_t>(y) * nx_;
    const std::int32_t* bottom = bp + static_cast<std::size_t>(y + b) * nx_;
    std::int32_t* out = blk_sum_.data() + static_cast<std::size_t>(y) * nx_;
    for (int x = 0; x < nx_; ++x) out[x] = bottom[x] - top[x];
  }
}

BlockMatch FastBlockMatcher::search(const cv::Mat& tmpl, const cv::Mat& image, cv::Point origin,
                                    SearchWindow window, cv::Point predicted, SearchStats* stats) {
  const int b = tmpl.rows;
  const SearchWindow w = clipWindow(window, image.size(), origin, b);
  BlockMatch best;
  if (w.empty()) return best;
  prepareTemplate(tmpl);
  const cv::Rect area(origin.x + w.min_dx, origin.y + w.min_dy, w.max_dx - w.min_dx + b,
                      w.max_dy - w.min_dy + b);
  prepareArea(image, area, b);

  SearchStats local;
  local.candidates = static_cast<std::uint64_t>(w.candidates());
  const std::int64_t n = std::int64_t{b} * b;
  const int aw = area.width;

  auto consider = [&](int dx, int dy) {
    const cv::Point v{dx, dy};
    const int i = dx - w.min_dx;
    const int j = dy - w.min_dy;
    const std::uint8_t* cand = image.ptr<std::uint8_t>(origin.y + dy) + origin.x + dx;
    const std::size_t step = image.step;
    if (!best.valid) {
      std::uint32_t ssd = 0;
      for (int r = 0; r < b; ++r) {
        const std::uint8_t* t = tmpl.ptr<std::uint8_t>(r);
        const std::uint8_t* c = cand + r * step;
        for (int x = 0; x < b; ++x) {
          const int d = int{t[x]} - int{c[x]};
          ssd += static_cast<std::uint32_t>(d * d);
        }
      }
      ++local.full_ssd;
      best = {true, v, ssd};
      return;
    }
    // The candidate wins only with SSD <= limit: a smaller SSD, or the same SSD and a better
    // (|v|^2, dy, dx). SSD is an integer, so "bound / k > limit" proves it cannot win.
    const bool loses_ties = !isBetter(best.ssd, v, best.ssd, best.v);
    const std::int64_t limit = std::int64_t{best.ssd} - (loses_ties ? 1 : 0);
    if (limit < 0) {
      ++local.sea_pruned;
      return;
    }
    const std::int64_t ds = t_sum_ - blk_sum_[static_cast<std::size_t>(j) * nx_ + i];
    if (ds * ds > limit * n) {
      ++local.sea_pruned;
      return;
    }
    const std::int64_t limit_b = limit * b;
    std::int64_t acc = 0;
    const std::int32_t* rs = row_seg_.data() + static_cast<std::size_t>(j) * nx_ + i;
    for (int r = 0; r < b; ++r) {
      const std::int64_t d = t_rows_[r] - rs[static_cast<std::size_t>(r) * nx_];
      acc += d * d;
    }
    if (acc > limit_b) {
      ++local.ppnm_pruned;
      return;
    }
    acc = 0;
    const std::int32_t* cs = col_seg_.data() + static_cast<std::size_t>(j) * aw + i;
    for (int c = 0; c < b; ++c) {
      const std::int64_t d = t_cols_[c] - cs[c];
      acc += d * d;
    }
    if (acc > limit_b) {
      ++local.ppnm_pruned;
      return;
    }
    std::int64_t ssd = 0;
    for (int r = 0; r < b; ++r) {
      const std::uint8_t* t = tmpl.ptr<std::uint8_t>(r);
      const std::uint8_t* c = cand + r * step;
      std::int32_t row = 0;
      for (int x = 0; x < b; ++x) {
        const int d = int{t[x]} - int{c[x]};
        row += d * d;
      }
      ssd += row;
      if (ssd > limit) {
        ++local.pde_pruned;
        return;
      }
    }
    ++local.full_ssd;
    best = {true, v, static_cast<std::uint32_t>(ssd)};
  };

  // Spiral of square rings around the (clamped) prediction.
  const int sx = std::clamp(predicted.x, w.min_dx, w.max_dx);
  const int sy = std::clamp(predicted.y, w.min_dy, w.max_dy);
  const int kmax = std::max({sx - w.min_dx, w.max_dx - sx, sy - w.min_dy, w.max_dy - sy});
  consider(sx, sy);
  for (int k = 1; k <= kmax; ++k) {
    const int x0 = std::max(sx - k, w.min_dx), x1 = std::min(sx + k, w.max_dx);
    if (sy - k >= w.min_dy)
      for (int x = x0; x <= x1; ++x) consider(x, sy - k);
    if (sy + k <= w.max_dy)
      for (int x = x0; x <= x1; ++x) consider(x, sy + k);
    const int y0 = std::max(sy - k + 1, w.min_dy), y1 = std::min(sy + k - 1, w.max_dy);
    if (sx - k >= w.min_dx)
      for (int y = y0; y <= y1; ++y) consider(sx - k, y);
    if (sx + k <= w.max_dx)
      for (int y = y0; y <= y1; ++y) consider(sx + k, y);
  }
  if (stats) stats->add(local);
  return best;
}

}  // namespace roomcast::motion

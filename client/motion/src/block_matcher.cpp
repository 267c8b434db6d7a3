#include "roomcast/motion/block_matcher.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "ssd_kernel.hpp"

namespace roomcast::motion {

using detail::rowSsd;

SearchWindow clipWindow(SearchWindow w, Size image, Point origin, int block_px) {
  w.min_dx = std::max(w.min_dx, -origin.x);
  w.max_dx = std::min(w.max_dx, image.width - block_px - origin.x);
  w.min_dy = std::max(w.min_dy, -origin.y);
  w.max_dy = std::min(w.max_dy, image.height - block_px - origin.y);
  return w;
}

std::uint32_t blockSsd(const GreyImage& tmpl, const GreyImage& image, Point at) {
  const int b = tmpl.height;
  std::uint32_t ssd = 0;
  for (int r = 0; r < b; ++r) {
    const std::uint8_t* t = tmpl.row(r);
    const std::uint8_t* c = image.row(at.y + r) + at.x;
    std::uint32_t row = 0;
    for (int x = 0; x < b; ++x) {
      const int d = int{t[x]} - int{c[x]};
      row += static_cast<std::uint32_t>(d * d);
    }
    ssd += row;
  }
  return ssd;
}

BlockMatch exhaustiveSearch(const GreyImage& tmpl, const GreyImage& image, Point origin,
                            SearchWindow window) {
  const SearchWindow w = clipWindow(window, image.size(), origin, tmpl.height);
  BlockMatch best;
  if (w.empty()) return best;
  for (int dy = w.min_dy; dy <= w.max_dy; ++dy) {
    for (int dx = w.min_dx; dx <= w.max_dx; ++dx) {
      const Point v{dx, dy};
      const std::uint32_t ssd = blockSsd(tmpl, image, origin + v);
      if (!best.valid || isBetter(ssd, v, best.ssd, best.v)) best = {true, v, ssd};
    }
  }
  return best;
}

std::uint32_t FastBlockMatcher::ssd(const GreyImage& tmpl, const GreyImage& image, Point at) {
  const int b = tmpl.height;
  std::uint32_t sum = 0;
  for (int r = 0; r < b; ++r) {
    const std::uint8_t* t = tmpl.row(r);
    const std::uint8_t* c = image.row(at.y + r) + at.x;
    sum += static_cast<std::uint32_t>(b == 17 ? rowSsd<17>(t, c, b) : rowSsd<0>(t, c, b));
  }
  return sum;
}

double parabolaOffset(double sm, double s0, double sp) {
  const double curvature = sm - 2.0 * s0 + sp;
  if (!(curvature > 0.0)) return 0.0;
  return std::clamp(0.5 * (sm - sp) / curvature, -0.5, 0.5);
}

void FastBlockMatcher::prepareTemplate(const GreyImage& tmpl) {
  const int b = tmpl.height;
  block_px_ = b;
  t_rows_.assign(b, 0);
  t_cols_.assign(b, 0);
  t_sum_ = 0;
  for (int r = 0; r < b; ++r) {
    const std::uint8_t* t = tmpl.row(r);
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
// Row segments are stored column-major so the B row sums of one candidate are contiguous.
void FastBlockMatcher::prepareArea(const GreyImage& image, Rect area, int b) {
  nx_ = area.width - b + 1;
  ny_ = area.height - b + 1;
  const int aw = area.width, ah = area.height;
  row_seg_.resize(static_cast<std::size_t>(ah) * nx_);
  col_seg_.resize(static_cast<std::size_t>(ny_) * aw);
  blk_sum_.resize(static_cast<std::size_t>(ny_) * nx_);
  prefix_.resize(static_cast<std::size_t>(ah + 1) * aw + 1);

  // Row prefix sums -> row segments, transposed: row_seg_[x * ah + y].
  std::int32_t* p = prefix_.data();
  for (int y = 0; y < ah; ++y) {
    const std::uint8_t* src = image.row(area.y + y) + area.x;
    p[0] = 0;
    for (int x = 0; x < aw; ++x) p[x + 1] = p[x] + src[x];
    for (int x = 0; x < nx_; ++x) row_seg_[static_cast<std::size_t>(x) * ah + y] = p[x + b] - p[x];
  }
  // Block sums: prefix of the row segments down each column (contiguous after transposing).
  for (int x = 0; x < nx_; ++x) {
    const std::int32_t* seg = row_seg_.data() + static_cast<std::size_t>(x) * ah;
    p[0] = 0;
    for (int y = 0; y < ah; ++y) p[y + 1] = p[y] + seg[y];
    for (int y = 0; y < ny_; ++y) blk_sum_[static_cast<std::size_t>(y) * nx_ + x] = p[y + b] - p[y];
  }
  // Column prefix sums (all columns at once, one row of the prefix per image row).
  std::int32_t* cp = prefix_.data();  // (ah + 1) x aw
  std::fill(cp, cp + aw, 0);
  for (int y = 0; y < ah; ++y) {
    const std::uint8_t* src = image.row(area.y + y) + area.x;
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
}

BlockMatch FastBlockMatcher::search(const GreyImage& tmpl, const GreyImage& image, Point origin,
                                    SearchWindow window, Point predicted, SearchStats* stats) {
  // The default block size gets loops with a compile-time trip count (unrolled, vectorised).
  switch (tmpl.height) {
    case 17:
      return searchImpl<17>(tmpl, image, origin, window, predicted, stats);
    case 15:
      return searchImpl<15>(tmpl, image, origin, window, predicted, stats);
    default:
      return searchImpl<0>(tmpl, image, origin, window, predicted, stats);
  }
}

template <int kB>
BlockMatch FastBlockMatcher::searchImpl(const GreyImage& tmpl, const GreyImage& image, Point origin,
                                        SearchWindow window, Point predicted, SearchStats* stats) {
  const int b = kB > 0 ? kB : tmpl.height;
  // Sums of squared row/column-sum differences: at most B * (255 B)^2, below 2^31 for B <= 19.
  using Acc = std::conditional_t<(kB > 0 && kB <= 19), std::int32_t, std::int64_t>;
  const SearchWindow w = clipWindow(window, image.size(), origin, b);
  BlockMatch best;
  if (w.empty()) return best;
  prepareTemplate(tmpl);
  const Rect area{origin.x + w.min_dx, origin.y + w.min_dy, w.max_dx - w.min_dx + b,
                  w.max_dy - w.min_dy + b};
  prepareArea(image, area, b);

  SearchStats local;
  local.candidates = static_cast<std::uint64_t>(w.candidates());
  const std::int64_t n = std::int64_t{b} * b;
  const int aw = area.width, ah = area.height;
  const std::size_t step = static_cast<std::size_t>(image.stride);
  const std::size_t tstep = static_cast<std::size_t>(tmpl.stride);
  const std::uint8_t* t0 = tmpl.row(0);
  const std::uint8_t* base = image.row(origin.y) + origin.x;

  // SSD of the candidate at `cand`, stopping (returning a value > limit) as soon as the
  // partial sum exceeds limit: partial distortion elimination, one row at a time.
  auto ssdUpTo = [&](const std::uint8_t* cand, std::int64_t limit) {
    std::int64_t ssd = 0;
    for (int r = 0; r < b; ++r) {
      ssd += rowSsd<kB>(t0 + r * tstep, cand + r * step, b);
      if (ssd > limit) return ssd;
    }
    return ssd;
  };

  // best.ssd * n and * b, kept with the best so the common rejection is one multiply-free
  // compare. The rejections below first assume the candidate wins ties (limit = best SSD);
  // only a candidate that survives is checked against its tie order.
  std::int64_t best_n = 0, best_b = 0;
  auto consider = [&](int dx, int dy) __attribute__((always_inline)) {
    const int i = dx - w.min_dx;
    const int j = dy - w.min_dy;
    // Signed throughout: dy * step with an unsigned step wraps for dy < 0 (UBSan: pointer
    // overflow), even though the address it lands on is the right one.
    const std::uint8_t* cand =
        base + static_cast<std::ptrdiff_t>(dy) * static_cast<std::ptrdiff_t>(step) + dx;
    const Point v{dx, dy};
    if (!best.valid) {
      const std::int64_t ssd = ssdUpTo(cand, INT64_MAX);
      ++local.full_ssd;
      best = {true, v, static_cast<std::uint32_t>(ssd)};
      best_n = std::int64_t{best.ssd} * n;
      best_b = std::int64_t{best.ssd} * b;
      return;
    }
    const std::int64_t ds = t_sum_ - blk_sum_[static_cast<std::size_t>(j) * nx_ + i];
    if (ds * ds > best_n) {
      ++local.sea_pruned;
      return;
    }
    // The candidate wins only with SSD <= limit: a smaller SSD, or the same SSD and a better
    // (|v|^2, dy, dx). SSD is an integer, so "bound / k > limit" proves it cannot win.
    const bool loses_ties = !isBetter(best.ssd, v, best.ssd, best.v);
    const std::int64_t limit = std::int64_t{best.ssd} - (loses_ties ? 1 : 0);
    if (limit < 0 || ds * ds > limit * n) {
      ++local.sea_pruned;
      return;
    }
    const std::int64_t limit_b = loses_ties ? limit * b : best_b;
    const std::int32_t* rs = row_seg_.data() + static_cast<std::size_t>(i) * ah + j;
    Acc acc = 0;
    for (int r = 0; r < b; ++r) {
      const Acc d = t_rows_[r] - rs[r];
      acc += d * d;
    }
    if (acc > limit_b) {
      ++local.ppnm_pruned;
      return;
    }
    const std::int32_t* cs = col_seg_.data() + static_cast<std::size_t>(j) * aw + i;
    acc = 0;
    for (int c = 0; c < b; ++c) {
      const Acc d = t_cols_[c] - cs[c];
      acc += d * d;
    }
    if (acc > limit_b) {
      ++local.ppnm_pruned;
      return;
    }
    const std::int64_t ssd = ssdUpTo(cand, limit);
    if (ssd > limit) {
      ++local.pde_pruned;
      return;
    }
    ++local.full_ssd;
    best = {true, v, static_cast<std::uint32_t>(ssd)};
    best_n = std::int64_t{best.ssd} * n;
    best_b = std::int64_t{best.ssd} * b;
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

#include "roomcast/motion/feature_selector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>

#include "portable_math.hpp"

namespace roomcast::motion {

FeatureSelector::FeatureSelector(FeatureParams params) : params_(params) {
  const int g = std::max(1, params_.grid);
  const double step = g > 1 ? static_cast<double>(params_.window_px) / g : 0.0;
  const double mid = (g - 1) / 2.0;
  for (int i = 0; i < g; ++i) offsets_.push_back(static_cast<int>(std::lround((i - mid) * step)));
  // Spiral from the centre: square rings of growing size, then nearer first inside a ring,
  // then a fixed angular order so the visiting order is fully defined.
  for (int j = 0; j < g; ++j)
    for (int i = 0; i < g; ++i) spiral_.push_back({i, j});
  auto key = [mid](Point p) {
    const double ox = p.x - mid, oy = p.y - mid;
    return std::make_tuple(std::max(std::abs(ox), std::abs(oy)), ox * ox + oy * oy,
                           detail::atan2Portable(oy, ox));
  };
  std::stable_sort(spiral_.begin(), spiral_.end(),
                   [&](Point a, Point b) { return key(a) < key(b); });
}

bool FeatureSelector::edgeMeasure(const GreyImage& gray, Point c, double& min_per_px,
                                  double& max_per_px) const {
  const int b = params_.block_px, h = b / 2, s = params_.edge_shift_px;
  const Rect inner{c.x - h - s, c.y - h - s, b + 2 * s, b + 2 * s};
  if ((inner & Rect{0, 0, gray.width, gray.height}) != inner) return false;
  const Point shifts[4] = {{s, 0}, {-s, 0}, {0, s}, {0, -s}};
  double lo = 1e300, hi = 0.0;
  for (const Point d : shifts) {
    std::uint32_t ssd = 0;
    for (int r = 0; r < b; ++r) {
      const std::uint8_t* a = gray.row(c.y - h + r) + (c.x - h);
      const std::uint8_t* o = gray.row(c.y - h + r + d.y) + (c.x - h + d.x);
      for (int x = 0; x < b; ++x) {
        const int e = int{a[x]} - int{o[x]};
        ssd += static_cast<std::uint32_t>(e * e);
      }
    }
    lo = std::min(lo, static_cast<double>(ssd));
    hi = std::max(hi, static_cast<double>(ssd));
  }
  min_per_px = lo / (b * b);
  max_per_px = hi / (b * b);
  return true;
}

// The edge test of select(): like edgeMeasure, but the shifts along +x and +y come first and
// a block whose smaller SSD already fails is rejected without computing the other two (an
// edge along x or y makes one of them small; the opposite shifts see the same edge).
bool FeatureSelector::passesEdgeTest(const GreyImage& gray, Point c, double& min_per_px) const {
  const int b = params_.block_px, h = b / 2, s = params_.edge_shift_px;
  const Rect inner{c.x - h - s, c.y - h - s, b + 2 * s, b + 2 * s};
  if ((inner & Rect{0, 0, gray.width, gray.height}) != inner) return false;
  const double n = static_cast<double>(b) * b;
  auto ssd = [&](Point d) {
    std::uint32_t sum = 0;
    for (int r = 0; r < b; ++r) {
      const std::uint8_t* a = gray.row(c.y - h + r) + (c.x - h);
      const std::uint8_t* o = gray.row(c.y - h + r + d.y) + (c.x - h + d.x);
      for (int x = 0; x < b; ++x) {
        const int e = int{a[x]} - int{o[x]};
        sum += static_cast<std::uint32_t>(e * e);
      }
    }
    return sum / n;
  };
  auto fails = [&](double lo, double hi) {
    return lo < params_.edge_min_ssd_per_px || lo < params_.edge_min_ratio * hi;
  };
  const double xp = ssd({s, 0}), yp = ssd({0, s});
  double lo = std::min(xp, yp), hi = std::max(xp, yp);
  if (fails(lo, hi)) return false;
  const double xm = ssd({-s, 0}), ym = ssd({0, -s});
  lo = std::min({lo, xm, ym});
  hi = std::max({hi, xm, ym});
  min_per_px = lo;
  return !fails(lo, hi);
}

Feature FeatureSelector::select(const GreyImage& gray, Point around, Rect allowed) {
  Feature best;
  const int b = params_.block_px, h = b / 2;
  allowed &= Rect{h, h, gray.width - b + 1, gray.height - b + 1};
  if (allowed.empty() || offsets_.empty()) return best;
  // Integral images of the area every candidate block covers (clipped to the frame).
  const Rect area =
      Rect{around.x + offsets_.front() - h, around.y + offsets_.front() - h,
           offsets_.back() - offsets_.front() + b, offsets_.back() - offsets_.front() + b} &
      Rect{0, 0, gray.width, gray.height};
  if (area.empty()) return best;
  // Integral images of I and I^2 (64-bit, so any window size is exact).
  const int iw = area.width + 1;
  sum_.assign(static_cast<std::size_t>(area.height + 1) * iw, 0);
  sqsum_.assign(sum_.size(), 0);
  for (int y = 0; y < area.height; ++y) {
    const std::uint8_t* src = gray.row(area.y + y) + area.x;
    std::int64_t row = 0, row_sq = 0;
    const std::size_t above = static_cast<std::size_t>(y) * iw, cur = above + iw;
    for (int x = 0; x < area.width; ++x) {
      row += src[x];
      row_sq += src[x] * src[x];
      sum_[cur + x + 1] = sum_[above + x + 1] + row;
      sqsum_[cur + x + 1] = sqsum_[above + x + 1] + row_sq;
    }
  }
  const double n = static_cast<double>(b) * b;
  auto variance = [&](Point c) {
    const std::size_t x0 = c.x - h - area.x, y0 = c.y - h - area.y;
    auto rect = [&](const std::vector<std::int64_t>& t) {
      return t[(y0 + b) * iw + x0 + b] - t[y0 * iw + x0 + b] - t[(y0 + b) * iw + x0] +
             t[y0 * iw + x0];
    };
    const double s = static_cast<double>(rect(sum_));
    const double q = static_cast<double>(rect(sqsum_));
    return std::max(0.0, (q - s * s / n) / n);
  };

  double fallback_variance = -1.0;
  Point fallback;
  for (const Point g : spiral_) {
    const Point c{around.x + offsets_[g.x], around.y + offsets_[g.y]};
    if (!allowed.contains(c)) continue;
    const Rect blk{c.x - h, c.y - h, b, b};
    if ((blk & area) != blk) continue;
    ++best.visited;
    const double var = variance(c);
    if (var > fallback_variance) {
      fallback_variance = var;
      fallback = c;
    }
    if (var < params_.min_variance) continue;
    double lo = 0.0;
    if (!passesEdgeTest(gray, c, lo)) continue;
    best = {true, true, c, var, lo, best.visited};
    return best;
  }
  if (fallback_variance >= 0.0) {
    double lo = 0.0, hi = 0.0;
    edgeMeasure(gray, fallback, lo, hi);  // reported only; the fallback failed a criterion
    best.found = true;
    best.strong = false;
    best.centre = fallback;
    best.variance = fallback_variance;
    best.edge_ssd_per_px = lo;
  }
  return best;
}

}  // namespace roomcast::motion

#pragma once
// SSD block matching: an exhaustive reference search and a fast search that returns exactly
// the same vector, SSD and tie-break as the reference.
//
// Convention: a template is a B x B block cut from the previous frame with its top-left
// corner at `origin`; a displacement v = (dx, dy) places the candidate block at origin + v in
// the current frame. SSD(v) = sum over the block of (template - candidate)^2, in 8-bit levels
// squared. The answer is the minimum of the key (SSD, dx^2 + dy^2, dy, dx) in lexicographic
// order over every displacement of the search window whose block lies inside the image, so
// the scan order of a search can never change its answer.
#include <cstdint>
#include <vector>

#include "roomcast/motion/grey_image.hpp"

namespace roomcast::motion {

// Inclusive displacement bounds, in pixels.
struct SearchWindow {
  int min_dx = -16;
  int max_dx = 16;
  int min_dy = -16;
  int max_dy = 16;

  static SearchWindow around(Point centre, int radius_px) {
    return {centre.x - radius_px, centre.x + radius_px, centre.y - radius_px, centre.y + radius_px};
  }
  bool contains(Point v) const {
    return v.x >= min_dx && v.x <= max_dx && v.y >= min_dy && v.y <= max_dy;
  }
  bool empty() const { return min_dx > max_dx || min_dy > max_dy; }
  int candidates() const { return empty() ? 0 : (max_dx - min_dx + 1) * (max_dy - min_dy + 1); }
};

struct BlockMatch {
  bool valid = false;     // false when no candidate block lies inside the image
  Point v;                // best displacement
  std::uint32_t ssd = 0;  // its SSD
};

// Counters of the fast search, to see which test eliminated how many candidates.
struct SearchStats {
  std::uint64_t candidates = 0;   // displacements in the clipped window
  std::uint64_t sea_pruned = 0;   // rejected by the block-sum (SEA) bound
  std::uint64_t ppnm_pruned = 0;  // rejected by the row or column-sum (PPNM) bound
  std::uint64_t pde_pruned = 0;   // rejected by partial distortion elimination
  std::uint64_t full_ssd = 0;     // SSD computed to the end
  void add(const SearchStats& o) {
    candidates += o.candidates;
    sea_pruned += o.sea_pruned;
    ppnm_pruned += o.ppnm_pruned;
    pde_pruned += o.pde_pruned;
    full_ssd += o.full_ssd;
  }
};

// True when candidate a = (ssd_a, va) is better than b = (ssd_b, vb) under the key
// (SSD, |v|^2, dy, dx). The same function decides in both searches.
inline bool isBetter(std::uint32_t ssd_a, Point va, std::uint32_t ssd_b, Point vb) {
  if (ssd_a != ssd_b) return ssd_a < ssd_b;
  const int ra = va.x * va.x + va.y * va.y;
  const int rb = vb.x * vb.x + vb.y * vb.y;
  if (ra != rb) return ra < rb;
  if (va.y != vb.y) return va.y < vb.y;
  return va.x < vb.x;
}

// The window restricted to displacements whose block lies inside an image of `size`.
SearchWindow clipWindow(SearchWindow window, Size image, Point origin, int block_px);

// SSD between `tmpl` (B x B) and the B x B block of `image` at top-left `at`. The block must
// lie inside the image.
std::uint32_t blockSsd(const GreyImage& tmpl, const GreyImage& image, Point at);

// Reference: computes the SSD of every candidate of the clipped window.
BlockMatch exhaustiveSearch(const GreyImage& tmpl, const GreyImage& image, Point origin,
                            SearchWindow window);

// Sub-pixel offset of the minimum from a parabola through the SSD at v-1, v, v+1 along one
// axis; in [-0.5, 0.5], 0 when the three values do not make a minimum.
double parabolaOffset(double ssd_minus, double ssd_centre, double ssd_plus);

// Fast exact search. Visits the window in a spiral of square rings starting at `predicted`
// (clamped into the window) and rejects a candidate as soon as it is proven not better than
// the best so far: first the SEA bound (T - C)^2 / N <= SSD from block sums, then the PPNM
// bounds sum_r (T_r - C_r)^2 / B <= SSD from row sums and from column sums (the SSD forms of
// Francis & de Jager 2002, both follow from Cauchy-Schwarz), then partial distortion
// elimination row by row. All bounds are compared in integers, so the result is bit for bit
// that of exhaustiveSearch(). Block, row and column sums of the search area come from prefix
// sums (integral images) built once per call.
//
// Lifecycle: one instance owns scratch buffers sized for the largest window seen; search()
// is not thread-safe, use one FastBlockMatcher per thread.
class FastBlockMatcher {
 public:
  BlockMatch search(const GreyImage& tmpl, const GreyImage& image, Point origin,
                    SearchWindow window, Point predicted, SearchStats* stats = nullptr);

  // blockSsd() with the search's vectorised row kernel (the same integer).
  static std::uint32_t ssd(const GreyImage& tmpl, const GreyImage& image, Point at);

 private:
  template <int kB>
  BlockMatch searchImpl(const GreyImage& tmpl, const GreyImage& image, Point origin,
                        SearchWindow window, Point predicted, SearchStats* stats);
  void prepareTemplate(const GreyImage& tmpl);
  void prepareArea(const GreyImage& image, Rect area, int block_px);

  int block_px_ = 0;
  std::int64_t t_sum_ = 0;
  std::vector<std::int32_t> t_rows_;  // row sums of the template
  std::vector<std::int32_t> t_cols_;  // column sums of the template
  // Search area: (ny + B - 1) rows x (nx + B - 1) columns of the current frame.
  int nx_ = 0, ny_ = 0;
  std::vector<std::int32_t> row_seg_;  // [(ny+B-1) x nx]: sum of B pixels along a row
  std::vector<std::int32_t> col_seg_;  // [ny x (nx+B-1)]: sum of B pixels down a column
  std::vector<std::int32_t> blk_sum_;  // [ny x nx]: sum of the B x B block
  std::vector<std::int32_t> prefix_;   // scratch for the prefix sums
};

}  // namespace roomcast::motion

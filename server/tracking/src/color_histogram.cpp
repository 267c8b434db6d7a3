#include "roomcast/tracking/color_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

const char* toString(ColorSpace space) {
  return space == ColorSpace::Hsv ? "hsv" : "bgr";
}

bool parseColorSpace(const std::string& text, ColorSpace& out) {
  if (text == "bgr") {
    out = ColorSpace::Bgr;
    return true;
  }
  if (text == "hsv") {
    out = ColorSpace::Hsv;
    return true;
  }
  return false;
}

bool HistogramLayout::valid() const {
  auto ok = [](int b) { return b >= 1 && b <= 64; };
  return ok(bins_c0) && ok(bins_c1) && ok(bins_c2) && size() <= 65536;
}

std::string HistogramLayout::describe() const {
  return std::to_string(bins_c0) + "x" + std::to_string(bins_c1) + "x" + std::to_string(bins_c2) +
         " " + toString(color_space);
}

bool wellFormed(const Ellipse& e, double min_axis_px) {
  return std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.hx) && std::isfinite(e.hy) &&
         e.hx >= min_axis_px && e.hy >= min_axis_px && std::abs(e.x) < 1e7 && std::abs(e.y) < 1e7 &&
         e.hx < 1e7 && e.hy < 1e7;
}

bool parseEllipse(const std::string& text, Ellipse& out) {
  Ellipse e;
  char c1 = 0, c2 = 0, c3 = 0;
  std::istringstream s(text);
  if (!(s >> e.x >> c1 >> e.y >> c2 >> e.hx >> c3 >> e.hy) || c1 != ',' || c2 != ',' || c3 != ',' ||
      !wellFormed(e, 1.0))
    return false;
  s >> std::ws;
  if (!s.eof()) return false;
  out = e;
  return true;
}

cv::Rect boundingRect(const Ellipse& e, cv::Size image) {
  if (!wellFormed(e, 0.0)) return {};
  const int x0 = std::max(0, static_cast<int>(std::ceil(e.x - e.hx)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(e.y - e.hy)));
  const int x1 = std::min(image.width - 1, static_cast<int>(std::floor(e.x + e.hx)));
  const int y1 = std::min(image.height - 1, static_cast<int>(std::floor(e.y + e.hy)));
  if (x1 < x0 || y1 < y0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

// ---------------------------------------------------------------- BinIndexer

namespace {
bool powerOfTwo(int v) {
  return v > 0 && (v & (v - 1)) == 0;
}
int log2i(int v) {
  int k = 0;
  while ((1 << k) < v) ++k;
  return k;
}
}  // namespace

BinIndexer::BinIndexer(const HistogramLayout& layout) : layout_(layout) {
  const bool hsv = layout.color_space == ColorSpace::Hsv;
  const int range0 = hsv ? 180 : 256;  // OpenCV's 8-bit hue is 0..179
  lut0_.resize(256);
  lut1_.resize(256);
  lut2_.resize(256);
  const int stride0 = layout.bins_c1 * layout.bins_c2;
  for (int v = 0; v < 256; ++v) {
    const int b0 = std::min(layout.bins_c0 - 1, v * layout.bins_c0 / range0);
    lut0_[v] = static_cast<std::uint16_t>(b0 * stride0);
    lut1_[v] = static_cast<std::uint16_t>((v * layout.bins_c1 / 256) * layout.bins_c2);
    lut2_[v] = static_cast<std::uint16_t>(v * layout.bins_c2 / 256);
  }
}

void BinIndexer::compute(const cv::Mat& bgr, cv::Rect roi, cv::Mat& bins) const {
  CV_Assert(bgr.type() == CV_8UC3);
  bins.create(bgr.size(), CV_16UC1);
  roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.empty()) return;
  const cv::Mat* src = &bgr;
  int ox = roi.x, oy = roi.y;
  if (layout_.color_space == ColorSpace::Hsv) {
    cv::cvtColor(bgr(roi), hsv_, cv::COLOR_BGR2HSV);
    src = &hsv_;
    ox = oy = 0;
  }
  // Fast path: power-of-two bins in BGR are shifts, done 16 pixels at a time.
  const bool shifts = layout_.color_space == ColorSpace::Bgr && powerOfTwo(layout_.bins_c0) &&
                      powerOfTwo(layout_.bins_c1) && powerOfTwo(layout_.bins_c2);
  const int k0 = log2i(layout_.bins_c0), k1 = log2i(layout_.bins_c1), k2 = log2i(layout_.bins_c2);
  for (int r = 0; r < roi.height; ++r) {
    const std::uint8_t* p = src->ptr<std::uint8_t>(oy + r) + 3 * ox;
    std::uint16_t* out = bins.ptr<std::uint16_t>(roi.y + r) + roi.x;
    int i = 0;
#if CV_SIMD128
    if (shifts) {
      for (; i + 16 <= roi.width; i += 16) {
        cv::v_uint8x16 b, g, rr;
        cv::v_load_deinterleave(p + 3 * i, b, g, rr);
        cv::v_uint16x8 b_lo, b_hi, g_lo, g_hi, r_lo, r_hi;
        cv::v_expand(b, b_lo, b_hi);
        cv::v_expand(g, g_lo, g_hi);
        cv::v_expand(rr, r_lo, r_hi);
        const cv::v_uint16x8 lo =
            ((b_lo >> (8 - k0)) << (k1 + k2)) | ((g_lo >> (8 - k1)) << k2) | (r_lo >> (8 - k2));
        const cv::v_uint16x8 hi =
            ((b_hi >> (8 - k0)) << (k1 + k2)) | ((g_hi >> (8 - k1)) << k2) | (r_hi >> (8 - k2));
        cv::v_store(out + i, lo);
        cv::v_store(out + i + 8, hi);
      }
    }
#endif
    for (; i < roi.width; ++i)
      out[i] =
          static_cast<std::uint16_t>(lut0_[p[3 * i]] + lut1_[p[3 * i + 1]] + lut2_[p[3 * i + 2]]);
  }
}

// ---------------------------------------------------------------- EllipseHistogram

EllipseHistogram::EllipseHistogram(int num_bins, int max_pixels)
    : hist_(static_cast<std::size_t>(std::max(1, num_bins)), 0.f),
      ring_(hist_.size(), 0.f),
      stamp_(hist_.size(), 0u),
      ring_stamp_(hist_.size(), 0u),
      max_pixels_(max_pixels) {
  touched_.resize(hist_.size());
  ring_touched_.resize(hist_.size());
}

namespace {
// One histogram being accumulated, held in locals so that the per-pixel update keeps its
// pointers and running total in registers (through the members, every store to a bin made the
// compiler reload them). add() ignores a bin outside the layout (a bin image of another
// layout: ignored rather than overrun) and stamps the bins it touches.
struct Accumulator {
  float* hist;
  std::uint32_t* stamp;
  std::uint16_t* touched;
  int count;
  std::uint32_t generation;
  std::uint32_t bins;
  float total;

  [[gnu::always_inline]] void add(std::uint16_t u, float w) {
    if (u >= bins) return;
    if (stamp[u] != generation) {
      stamp[u] = generation;
      touched[count++] = u;
    }
    hist[u] += w;
    total += w;
  }
};
}  // namespace

double EllipseHistogram::compute(const cv::Mat& bins, const Ellipse& e, double ring_scale) {
  for (int i = 0; i < n_touched_; ++i) hist_[touched_[i]] = 0.f;
  for (int i = 0; i < n_ring_touched_; ++i) ring_[ring_touched_[i]] = 0.f;
  n_touched_ = n_ring_touched_ = 0;
  sqrt_ready_ = ring_sqrt_ready_ = false;
  vsum_for_ = nullptr;
  total_ = ring_total_ = 0.0;
  if (++generation_ == 0) {  // wrapped: forget every old stamp
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    std::fill(ring_stamp_.begin(), ring_stamp_.end(), 0u);
    generation_ = 1;
  }
  if (bins.empty() || bins.type() != CV_16UC1 || !wellFormed(e, 0.5)) return 0.0;
  const bool ring = ring_scale > 1.0 && std::isfinite(ring_scale);
  const double outer = ring ? ring_scale : 1.0;

  const double area = std::numbers::pi * e.hx * e.hy;
  // A grid of sx x sy pixels with sx * sy >= area / max_pixels: between square strides the
  // columns are thinned first (an ellipse of 1.7x the budget read every other column, not
  // every pixel, which was most of the tracker's time on 12x18 px heads).
  int sx = 1, sy = 1;
  if (max_pixels_ > 0 && area > max_pixels_) {
    const double want = area / max_pixels_;
    sy = std::max(1, static_cast<int>(std::sqrt(want)));
    sx = std::max(sy, static_cast<int>(std::ceil(want / sy - 1e-9)));
  }
  const int stride = sy;
  const int ring_stride = 2 * sx;  // the ring only needs a rough histogram
  const float inv_hx2 = static_cast<float>(1.0 / (e.hx * e.hx));
  const double inv_hy2 = 1.0 / (e.hy * e.hy);
  const float cx = static_cast<float>(e.x);

  // Rows on a grid of `stride` starting at the (outer) top; the first visible row keeps
  // that phase so a partly visible ellipse samples the same rows as a whole one.
  int j = static_cast<int>(std::ceil(e.y - outer * e.hy));
  const int j_end = std::min(bins.rows - 1, static_cast<int>(std::floor(e.y + outer * e.hy)));
  if (j < 0) j += ((-j + stride - 1) / stride) * stride;
  const auto bins_count = static_cast<std::uint32_t>(hist_.size());
  Accumulator inner{hist_.data(), stamp_.data(), touched_.data(), 0, generation_, bins_count, 0.f};
  Accumulator outer_ring{
      ring_.data(), ring_stamp_.data(), ring_touched_.data(), 0, generation_, bins_count, 0.f};
  int row_index = 0;
  for (; j <= j_end; j += stride, ++row_index) {
    const double dy = j - e.y;
    const double ry = dy * dy * inv_hy2;
    const std::uint16_t* row = bins.ptr<std::uint16_t>(j);
    double inner_half = -1.0;
    if (ry < 1.0) {
      inner_half = e.hx * std::sqrt(1.0 - ry);
      int i = static_cast<int>(std::ceil(e.x - inner_half));
      const int i_end = std::min(bins.cols - 1, static_cast<int>(std::floor(e.x + inner_half)));
      if (i < 0) i += ((-i + sx - 1) / sx) * sx;
      const float row_weight = static_cast<float>(1.0 - ry);
      for (; i <= i_end; i += sx) {
        const float dx = static_cast<float>(i) - cx;
        const float w = row_weight - dx * dx * inv_hx2;
        if (w <= 0.f) continue;
        inner.add(row[i], w);
      }
    }
    if (!ring || (row_index & 1)) continue;  // ring rows on the coarser grid
    const double ro = ry / (outer * outer);
    if (ro >= 1.0) continue;
    const double outer_half = e.hx * outer * std::sqrt(1.0 - ro);
    // Left and right segments between the outer and inner ellipse.
    const int lo0 = std::max(0, static_cast<int>(std::ceil(e.x - outer_half)));
    const int hi1 = std::min(bins.cols - 1, static_cast<int>(std::floor(e.x + outer_half)));
    const int lo1 = inner_half >= 0 ? static_cast<int>(std::ceil(e.x - inner_half)) - 1 : hi1;
    const int hi0 = inner_half >= 0 ? static_cast<int>(std::floor(e.x + inner_half)) + 1 : hi1 + 1;
    for (int i = lo0; i <= std::min(lo1, hi1); i += ring_stride) outer_ring.add(row[i], 1.f);
    for (int i = std::max(hi0, lo0); i <= hi1; i += ring_stride) outer_ring.add(row[i], 1.f);
  }
  n_touched_ = inner.count;
  n_ring_touched_ = outer_ring.count;
  total_ = inner.total;
  ring_total_ = outer_ring.total;
  if (total_ <= 0.0) return 0.0;
  // The kernel's mass over the whole ellipse is pi hx hy / 2 (per sampled pixel: / stride^2).
  const double full_mass = area / 2.0 / (sx * sy);
  return std::min(1.0, total_ / full_mass);
}

double EllipseHistogram::ringBhattacharyya(const std::vector<float>& sqrt_q) const {
  if (ring_total_ <= 0.0 || sqrt_q.size() != ring_.size()) return 0.0;
  if (!ring_sqrt_ready_) {
    sqrt_ring_.resize(static_cast<std::size_t>(n_ring_touched_));
    for (int i = 0; i < n_ring_touched_; ++i) sqrt_ring_[i] = std::sqrt(ring_[ring_touched_[i]]);
    ring_sqrt_ready_ = true;
  }
  float s = 0.f;
  for (int i = 0; i < n_ring_touched_; ++i) s += sqrt_ring_[i] * sqrt_q[ring_touched_[i]];
  return std::min(1.0, static_cast<double>(s) / std::sqrt(ring_total_));
}

double EllipseHistogram::bhattacharyya(const std::vector<float>& sqrt_q) const {
  if (total_ <= 0.0 || sqrt_q.size() != hist_.size()) return 0.0;
  if (!sqrt_ready_) {
    sqrt_hist_.resize(static_cast<std::size_t>(n_touched_));
    for (int i = 0; i < n_touched_; ++i) sqrt_hist_[i] = std::sqrt(hist_[touched_[i]]);
    sqrt_ready_ = true;
  }
  float s = 0.f;
  for (int i = 0; i < n_touched_; ++i) s += sqrt_hist_[i] * sqrt_q[touched_[i]];
  return std::min(1.0, static_cast<double>(s) / std::sqrt(total_));
}

double EllipseHistogram::weightedBhattacharyya(const std::vector<float>& wq,
                                               const std::vector<float>& v) const {
  if (total_ <= 0.0 || wq.size() != hist_.size() || v.size() != hist_.size()) return 0.0;
  if (!sqrt_ready_) {
    sqrt_hist_.resize(static_cast<std::size_t>(n_touched_));
    for (int i = 0; i < n_touched_; ++i) sqrt_hist_[i] = std::sqrt(hist_[touched_[i]]);
    sqrt_ready_ = true;
  }
  if (vsum_for_ != v.data()) {  // sum v_u h_u, once per histogram for all models
    float s = 0.f;
    for (int i = 0; i < n_touched_; ++i) s += v[touched_[i]] * hist_[touched_[i]];
    vsum_ = s;
    vsum_for_ = v.data();
  }
  if (vsum_ <= 0.0) return 0.0;
  float s = 0.f;
  for (int i = 0; i < n_touched_; ++i) s += sqrt_hist_[i] * wq[touched_[i]];
  return std::min(1.0, static_cast<double>(s) / std::sqrt(vsum_));
}

void EllipseHistogram::ringNormalized(std::vector<float>& out) const {
  out.assign(ring_.size(), 0.f);
  if (ring_total_ <= 0.0) return;
  const float inv = static_cast<float>(1.0 / ring_total_);
  for (int i = 0; i < n_ring_touched_; ++i) out[ring_touched_[i]] = ring_[ring_touched_[i]] * inv;
}

void EllipseHistogram::normalized(std::vector<float>& out) const {
  out.assign(hist_.size(), 0.f);
  if (total_ <= 0.0) return;
  const float inv = static_cast<float>(1.0 / total_);
  for (int i = 0; i < n_touched_; ++i) out[touched_[i]] = hist_[touched_[i]] * inv;
}

// ---------------------------------------------------------------- free functions

void modelRhos(EllipseHistogram& hist, const cv::Mat& bins, const Ellipse& e,
               const std::vector<std::vector<float>>& sqrt_q, double min_visible,
               std::vector<double>& rho) {
  rho.resize(sqrt_q.size());
  const double visible = hist.compute(bins, e);
  for (std::size_t m = 0; m < sqrt_q.size(); ++m)
    rho[m] = visible >= min_visible ? hist.bhattacharyya(sqrt_q[m]) : 0.0;
}

std::vector<float> ellipseHistogram(const cv::Mat& bgr, const Ellipse& e,
                                    const HistogramLayout& layout) {
  if (bgr.empty() || bgr.type() != CV_8UC3 || !layout.valid()) return {};
  const cv::Rect box = boundingRect(e, bgr.size());
  if (box.empty()) return {};
  cv::Mat bins(bgr.size(), CV_16UC1, cv::Scalar(0));
  BinIndexer(layout).compute(bgr, box, bins);
  EllipseHistogram h(layout.size());
  if (h.compute(bins, e) <= 0.0) return {};
  std::vector<float> out;
  h.normalized(out);
  return out;
}

double bhattacharyya(const std::vector<float>& p, const std::vector<float>& q) {
  if (p.size() != q.size() || p.empty()) return 0.0;
  double s = 0.0;
  for (std::size_t u = 0; u < p.size(); ++u)
    if (p[u] > 0.f && q[u] > 0.f) s += std::sqrt(static_cast<double>(p[u]) * q[u]);
  return std::min(1.0, s);
}

std::vector<float> sqrtHistogram(const std::vector<float>& q) {
  std::vector<float> out(q.size());
  for (std::size_t u = 0; u < q.size(); ++u) out[u] = std::sqrt(std::max(0.f, q[u]));
  return out;
}

std::vector<float> backgroundWeights(const std::vector<float>& background, int num_bins,
                                     double strength) {
  std::vector<float> v(static_cast<std::size_t>(std::max(0, num_bins)), 1.f);
  if (background.size() != v.size() || !(strength > 0)) return v;
  float smallest = 0.f;
  for (float o : background)
    if (o > 0.f && (smallest == 0.f || o < smallest)) smallest = o;
  if (smallest <= 0.f) return v;
  const float s = static_cast<float>(std::min(1.0, strength));
  for (std::size_t u = 0; u < v.size(); ++u)
    if (background[u] > 0.f) v[u] = (1.f - s) + s * std::min(1.f, smallest / background[u]);
  return v;
}

std::vector<float> weightedSqrtHistogram(const std::vector<float>& q, const std::vector<float>& v) {
  std::vector<float> out(q.size(), 0.f);
  if (v.size() != q.size()) return out;
  double sum = 0;
  for (std::size_t u = 0; u < q.size(); ++u) sum += static_cast<double>(v[u]) * std::max(0.f, q[u]);
  if (sum <= 0) return out;
  for (std::size_t u = 0; u < q.size(); ++u)
    out[u] = static_cast<float>(v[u] * std::sqrt(std::max(0.f, q[u]) / sum));  // sqrt(v q')
  return out;
}

}  // namespace roomcast::tracking

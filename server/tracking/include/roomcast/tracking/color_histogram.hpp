#pragma once
// Kernel-weighted colour histograms of elliptic image regions and the Bhattacharyya
// coefficient (seeds/color-tracking-multi-camera.txt §2). The hot path is split in two so a
// particle filter pays the colour conversion once per frame: BinIndexer turns a frame (or a
// part of it) into an image of bin indices, and EllipseHistogram accumulates the histogram
// of one ellipse from that image with the kernel k(r) = 1 - r^2, touching only the bins it
// uses. Pure computation; an EllipseHistogram is scratch memory for one thread.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast::tracking {

enum class ColorSpace { Bgr, Hsv };

const char* toString(ColorSpace space);
// "bgr" or "hsv"; false for anything else.
bool parseColorSpace(const std::string& text, ColorSpace& out);

// How colours map to bins: bins per channel of the colour space (B, G, R or H, S, V).
struct HistogramLayout {
  int bins_c0 = 8;
  int bins_c1 = 8;
  int bins_c2 = 8;
  ColorSpace color_space = ColorSpace::Bgr;

  int size() const { return bins_c0 * bins_c1 * bins_c2; }
  bool valid() const;            // every channel in [1, 64] and size() <= 65536
  std::string describe() const;  // e.g. "8x8x8 bgr"
  bool operator==(const HistogramLayout&) const = default;
};

// An axis-aligned ellipse in image pixels (origin at the top-left pixel's centre).
struct Ellipse {
  double x = 0, y = 0;    // centre
  double hx = 0, hy = 0;  // half axes
};

// True when the centre and axes are finite and both axes are at least `min_axis_px`.
bool wellFormed(const Ellipse& e, double min_axis_px = 0.5);
// "x,y,hx,hy" (pixels, as the tools take it on the command line), well formed with both axes
// at least 1 px and nothing after it; false otherwise.
bool parseEllipse(const std::string& text, Ellipse& out);
// The pixels the ellipse covers, clipped to `image` (may be empty).
cv::Rect boundingRect(const Ellipse& e, cv::Size image);

// The kernel of the adaptive colour particle filter: k(r) = 1 - r^2 for r < 1, else 0,
// where r^2 is the squared normalised distance from the ellipse centre.
inline float kernelWeight(float r2) {
  return r2 < 1.f ? 1.f - r2 : 0.f;
}

// Maps BGR pixels to histogram bin indices (CV_16UC1, one index in [0, layout.size()) per
// pixel). compute() writes only `roi` of `bins`, which it (re)allocates to the frame size.
class BinIndexer {
 public:
  explicit BinIndexer(const HistogramLayout& layout = {});
  const HistogramLayout& layout() const { return layout_; }
  // `bgr` must be CV_8UC3. `roi` is clipped to the frame.
  void compute(const cv::Mat& bgr, cv::Rect roi, cv::Mat& bins) const;
  void compute(const cv::Mat& bgr, cv::Mat& bins) const {
    compute(bgr, cv::Rect(0, 0, bgr.cols, bgr.rows), bins);
  }

 private:
  HistogramLayout layout_;
  std::vector<std::uint16_t> lut0_, lut1_, lut2_;  // channel value -> weighted bin offset
  mutable cv::Mat hsv_;                            // scratch for the HSV conversion
};

// Accumulates the kernel-weighted histogram of one ellipse over a bin-index image. Large
// ellipses are subsampled on a regular grid so that at most about `max_pixels` pixels are
// read. Reusable: compute() starts from an empty histogram each time, without allocating.
class EllipseHistogram {
 public:
  explicit EllipseHistogram(int num_bins = 512, int max_pixels = 0 /* 0 = all */);
  int numBins() const { return static_cast<int>(hist_.size()); }
  void setMaxPixels(int max_pixels) { max_pixels_ = max_pixels; }

  // Returns the fraction of the ellipse's kernel mass that lies inside the image, [0, 1];
  // 0 (and an empty histogram) for ellipses that are malformed or wholly outside.
  // With `ring_scale` > 1 it also accumulates the unweighted histogram of the surrounding
  // ring (1 <= r < ring_scale), read on a coarser grid.
  double compute(const cv::Mat& bins, const Ellipse& e, double ring_scale = 0.0);
  bool empty() const { return total_ <= 0.0; }
  // rho = sum_u sqrt(p_u q_u) given sqrt(q) (see sqrtHistogram); 0 for an empty histogram.
  double bhattacharyya(const std::vector<float>& sqrt_q) const;
  // The same for the ring of the last compute() (0 when it had no ring or no ring pixels).
  double ringBhattacharyya(const std::vector<float>& sqrt_q) const;
  // Background-weighted rho (Ning et al. 2012, corrected background-weighted histogram):
  // both histograms reweighted by v_u (see backgroundWeights), p'_u = v_u p_u / sum v p,
  // rho' = sum_u sqrt(p'_u q'_u). `wq` holds sqrt(v_u q'_u) (see weightedSqrtHistogram).
  double weightedBhattacharyya(const std::vector<float>& wq, const std::vector<float>& v) const;
  // The normalised histogram p (sums to 1, all zeros when empty).
  void normalized(std::vector<float>& out) const;
  // The normalised ring histogram of the last compute() (all zeros without ring pixels).
  void ringNormalized(std::vector<float>& out) const;

 private:
  std::vector<float> hist_, ring_;
  std::vector<std::uint32_t> stamp_, ring_stamp_;
  std::vector<std::uint16_t> touched_, ring_touched_;  // the first n_touched_ ... are in use
  int n_touched_ = 0, n_ring_touched_ = 0;
  // sqrt of the touched bins, filled by the first bhattacharyya() after compute(), so that
  // comparing one histogram with several models takes one square root per bin, not one per
  // bin and model.
  mutable std::vector<float> sqrt_hist_, sqrt_ring_;
  mutable bool sqrt_ready_ = false, ring_sqrt_ready_ = false;
  mutable const float* vsum_for_ = nullptr;  // sum v_u h_u cached for this weight vector
  mutable double vsum_ = 0.0;
  std::uint32_t generation_ = 0;
  double total_ = 0.0, ring_total_ = 0.0;
  int max_pixels_ = 0;
};

// rho of the ellipse `e` over `bins` against each model, given the models' sqrt histograms:
// rho[m] for sqrt_q[m] (rho resized to match), all 0 when less than `min_visible` of the
// ellipse's kernel mass lies in the image. `hist` is left holding e's histogram.
void modelRhos(EllipseHistogram& hist, const cv::Mat& bins, const Ellipse& e,
               const std::vector<std::vector<float>>& sqrt_q, double min_visible,
               std::vector<double>& rho);

// Convenience for enrolment and tests: the normalised kernel histogram of an ellipse in a
// BGR frame (CV_8UC3). Empty vector when the ellipse is malformed or outside the frame.
std::vector<float> ellipseHistogram(const cv::Mat& bgr, const Ellipse& e,
                                    const HistogramLayout& layout = {});
// Bhattacharyya coefficient of two normalised histograms of the same size; 0 on mismatch.
double bhattacharyya(const std::vector<float>& p, const std::vector<float>& q);
std::vector<float> sqrtHistogram(const std::vector<float>& q);

// Background weights of the corrected background-weighted histogram (CBWH, Ning, Zhang,
// Zhang & Wu 2012): v_u = min(1, o* / o_u) for the background histogram o of the target's
// surround (o* its smallest non-zero bin; 1 where o_u = 0), so colours common around the
// target count less in both the model and the candidates. `strength` in [0, 1] blends from
// no weighting (0: v = 1) to the paper's weights (1). Empty `background`: all ones.
std::vector<float> backgroundWeights(const std::vector<float>& background, int num_bins,
                                     double strength);
// sqrt(v_u q'_u) with q'_u = v_u q_u / sum v q: what weightedBhattacharyya() takes for a
// model q. All zeros when v q vanishes everywhere.
std::vector<float> weightedSqrtHistogram(const std::vector<float>& q, const std::vector<float>& v);

}  // namespace roomcast::tracking

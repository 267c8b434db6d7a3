#pragma once
// A discriminative correlation filter (MOSSE, Bolme et al. 2010, with several feature channels
// as in Danelljan et al.'s DSST, 2014) over the target's box and its surround: the layout
// cue of the tracker (tracker.hpp, Params::correlation_*). The colour histograms of the
// particle filter have no layout; this filter learns where gradients and colours lie in a
// window of (1 + padding) times the box, online, so it follows a head that turns away from
// the camera and tells the head from a skin-coloured patch beside it.
//
// Features, on a grid of cells (the target spans about `cells_across` cells, whatever its
// size in pixels, so the cost does not grow with the target): per cell a 9-bin histogram of
// unsigned gradient orientations weighted by magnitude (normalised by the gradient energy of
// the cell's 2x2 neighbourhood and clipped at 0.2, as HOG), the mean grey level and the
// means of Lab's a and b; times a Hann window. The window lies on whole frame pixels (so that
// cv::resize resamples it; its centre within half a pixel of the box's), and the label's peak
// where the box's centre lies in it. The filter, per channel l in the Fourier domain, is
// N_l / D with N_l = G conj(F_l), D = sum_k |F_k|^2 + lambda, G the transform of that
// Gaussian label; it is learned as N <- (1 - eta) N + eta N_new (D alike).
// detect() correlates it with the window around a box at three scales and returns the best
// peak (sub-cell, by a parabola through its neighbours), its value and its peak-to-sidelobe
// ratio. Pure computation, one instance per thread.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/hal/hal.hpp>

namespace roomcast::tracking {

class CorrelationFilter {
 public:
  struct Params {
    double padding = 1.5;         // window = (1 + padding) x the box (KCF's, DSST's)
    double learning_rate = 0.02;  // eta
    double lambda = 1e-2;         // regularisation of D
    double sigma_factor = 0.1;    // Gaussian label sigma = this x the target's size in cells
    int cells_across = 10;        // sqrt(w h) of the target, in cells
    double scale_step = 1.03;     // detect() tries box / step, box, box x step
    double scale_penalty = 0.98;  // a peak at another scale counts this much
    double reuse_cells = 1.0;     // update(bgr, detection) learns from the searched window
                                  // when the peak is at most this far from its centre
  };

  struct Detection {
    bool ok = false;
    cv::Rect2d box;        // in the frame
    double peak = 0;       // response at the peak (about 1 on the frame the filter learned)
    double psr = 0;        // (peak - mean) / std of the response outside the peak's neighbourhood
    double scale = 1;      // the chosen scale, relative to the box detect() was given
    double shift = 0;      // the peak's distance from the searched window's centre, in cells
    std::uint64_t id = 0;  // which detect() call found it (see update(bgr, detection))
  };

  CorrelationFilter() = default;
  explicit CorrelationFilter(const Params& params) : params_(params) {}

  // Starts a new filter from `box` in `bgr` (CV_8UC3). False (and not ready) for a box
  // smaller than 2x2 px or a frame without pixels.
  bool init(const cv::Mat& bgr, const cv::Rect2d& box);
  bool ready() const { return ready_; }
  void clear() { ready_ = false; }

  // The best match around `box` (the window may reach outside the frame: borders repeat).
  Detection detect(const cv::Mat& bgr, const cv::Rect2d& box, bool scales = true);
  // Learns `box` at learning_rate (after init()).
  void update(const cv::Mat& bgr, const cv::Rect2d& box);
  // Learns the box of `d`, which the last detect() found in `bgr`: from the window detect()
  // searched when the peak lies within reuse_cells of its centre (the window learning would
  // resample again, up to that shift), else as update(bgr, d.box).
  void update(const cv::Mat& bgr, const Detection& d);

  const Params& params() const { return params_; }

 private:
  // The window around `box` resampled to the feature grid; features_ holds the channels and
  // window_ where the window lay.
  void extract(const cv::Mat& bgr, const cv::Rect2d& box);
  void makePlans();
  // The DFT of a CV_32FC1 image of cells_ (OpenCV's packed CCS spectrum, CV_32FC1).
  void forward(const cv::Mat& image, cv::Mat& spectrum) const;
  void transform();                       // spectra_ <- DFT of features_
  void makeLabel(const cv::Rect2d& box);  // label_ <- G, its peak at the box in window_
  void learn(const std::vector<cv::Mat>& spectra, double rate);

  Params params_;
  bool ready_ = false;
  cv::Size cells_;                  // feature grid (DFT-friendly sizes)
  cv::Size2d window_rel_{1, 1};     // the window's sides / the box's
  cv::Rect2d window_;               // the last extract()'s window, on whole frame pixels
  cv::Mat label_;                   // G (CCS, as every spectrum here)
  std::vector<cv::Mat> numerator_;  // N_l
  cv::Mat denominator_;             // D, real, in each Re and Im slot
  cv::Mat divisor_;                 // D + lambda, what detect() divides by
  cv::Mat hann_;
  cv::Ptr<cv::hal::DFT2D> dft_, idft_;  // the transforms' plans for cells_ (makePlans())
  // The last detect()'s best scale: its window and spectra, its id and frame.
  cv::Rect2d detected_window_;
  std::vector<cv::Mat> detected_spectra_;
  std::uint64_t detections_ = 0;
  const void* detected_in_ = nullptr;
  // Scratch.
  cv::Mat roi_grey_, patch_, colour_, grey_, lab_, lab_float_, gx_, gy_, mag_, angle_, label_img_;
  std::vector<float> label_gx_;
  std::vector<cv::Mat> features_, spectra_;
  cv::Mat energy_, norm_, spectral_energy_, response_spec_, product_, response_;
};

}  // namespace roomcast::tracking

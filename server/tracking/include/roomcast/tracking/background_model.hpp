#pragma once
// BackgroundModel: what the tracker knows of the background and of the target's surround. (1)
// The appearance thresholds: rho's mean mu and deviation sigma per model over a grid of
// background ellipses (away from known positions) on the first background_frames frames, the
// threshold max(appearance_min_rho, mu + k sigma) (seeds/color-tracking-multi-camera.txt §4).
// (2) The background histogram of the target's surround (the ring of the initAround()
// ellipses, else the whole first frame) and from it the CBWH weights (background_weighting).
// (3) The ring base: per model the ring rho of the initAround() ellipses, the level of target
// colour a real target's surround holds. sampleScore() combines them into a sample's colour
// score (Tracker::Params::surround_weight, surround_background_weight). Lifecycle: setModels()
// with the tracker's models; while calibrating(), measure() once per frame on the whole frame's
// bins; resetStatistics() / resetHistogram() forget what was measured (a reset, other views).
// Pure computation, one thread.

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class BackgroundModel {
 public:
  explicit BackgroundModel(const Tracker::Params& params);

  // New models: the statistics are measured again when the number of models changed; the
  // background histogram and weights are kept when they were measured for as many models.
  void setModels(const std::vector<TargetModel>& models);
  // Forget mu, sigma, thresholds and the ring base: measured again from the next frame.
  void resetStatistics(std::size_t num_models);
  // Forget the background histogram and weights (measured on the next first calibrating frame)
  // unless `keep` (new models for the same background: only their weighted histograms change).
  void resetHistogram(const std::vector<TargetModel>& models, bool keep = false);
  // Model m's histogram changed (adaptation): its background-weighted histogram follows.
  void modelChanged(std::size_t m, const std::vector<float>& histogram);
  // The next measure() also takes the ring base at its known positions (after initAround()).
  void measureRingBaseNext(bool next) { ring_base_pending_ = next; }

  bool calibrating() const { return frames_done_ < params_.background_frames; }
  // One frame of the background: `bins` of the whole frame, `hist` scratch, `sqrt_q` the
  // models' sqrt histograms, `known` the initAround() ellipses (may be empty) and `axes` the
  // size of the background ellipses when there are none.
  void measure(const cv::Mat& bins, EllipseHistogram& hist, const std::vector<TargetModel>& models,
               const std::vector<std::vector<float>>& sqrt_q, const std::vector<Ellipse>& known,
               cv::Size2d axes);

  // The ring the surround terms look at (surround_scale), 0 when both are off.
  double ringScale() const { return ring_scale_; }
  double threshold(std::size_t m) const { return threshold_[m]; }
  const std::vector<double>& thresholds() const { return threshold_; }
  const std::vector<double>& mu() const { return mu_; }
  const std::vector<double>& sigma() const { return sd_; }
  double ringBase(std::size_t m) const { return ring_base_[m]; }
  bool weighted() const { return weighted_; }

  // The weight score of model m for the ellipse last computed in `hist` (with the ring when
  // ringScale() > 0): its rho (background weighted when that is on, else `rho`, the plain one)
  // minus surround_weight times the ring's rho^2 above the ring base's square, minus
  // surround_background_weight times how much more the ring looks like the model than like the
  // background. `sqrt_q` is model m's sqrt histogram.
  double sampleScore(const EllipseHistogram& hist, std::size_t m, double rho,
                     const std::vector<float>& sqrt_q) const {
    // The ring's rho squared: a ring that looks like the target (an ellipse shrunk inside the
    // head) costs nearly w, while the ring of a well-fitted head, which always holds some
    // neck, ear or hair (rho ~0.3), costs ~0.05 instead of ~0.15, which used to let a
    // look-alike with a plain-wall surround outscore the target. Only the part above the
    // known target's own ring costs (the ring base).
    const double ring_rho = ring_scale_ > 0 ? hist.ringBhattacharyya(sqrt_q) : 0.0;
    const double base = ring_base_[m];
    const double plain = weighted_ ? hist.weightedBhattacharyya(wq_[m], bg_v_) : rho;
    double score =
        plain - params_.surround_weight * std::max(0.0, ring_rho * ring_rho - base * base);
    const double gamma_bg = sqrt_bg_.empty() ? 0.0 : params_.surround_background_weight;
    if (gamma_bg > 0 && ring_scale_ > 0)
      score -= gamma_bg * std::max(0.0, ring_rho - hist.ringBhattacharyya(sqrt_bg_));
    return score;
  }

 private:
  void measureStatistics(const cv::Mat& bins, EllipseHistogram& hist,
                         const std::vector<std::vector<float>>& sqrt_q,
                         const std::vector<Ellipse>& known, cv::Size2d axes);
  void measureRingBase(const cv::Mat& bins, EllipseHistogram& hist,
                       const std::vector<std::vector<float>>& sqrt_q,
                       const std::vector<Ellipse>& known);
  void measureHistogram(const cv::Mat& bins, EllipseHistogram& hist,
                        const std::vector<TargetModel>& models, const std::vector<Ellipse>& known);

  Tracker::Params params_;
  double ring_scale_ = 0;
  int frames_done_ = 0;
  std::vector<std::vector<double>> bg_rho_;  // per model, every background ellipse so far
  std::vector<double> mu_, sd_, threshold_;
  std::vector<double> ring_base_;  // per model: ring rho of the initAround ellipse (0: none)
  bool ring_base_pending_ = false;
  // The target's background: sqrt of its histogram, the CBWH weights v and per model
  // sqrt(v q') (weightedBhattacharyya).
  std::vector<float> sqrt_bg_, bg_v_, scratch_;
  std::vector<std::vector<float>> wq_;
  bool weighted_ = false;
};

}  // namespace roomcast::tracking

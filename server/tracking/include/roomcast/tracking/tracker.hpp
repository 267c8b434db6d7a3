#pragma once
// The colour particle-filter tracker of one camera (seeds/color-tracking-multi-camera.txt
// §2-4): N samples of the ellipse state s = {x, y, vx, vy, hx, hy, scale_rate}, a first-order
// motion model with Gaussian noise, kernel-weighted colour histograms compared to several
// target models (front, side, back) by the Bhattacharyya coefficient, systematic
// resampling and the estimate E[S]. The appearance condition rho > mu + k sigma (mu, sigma
// measured over background ellipses of the first frame(s)) and the kick-off fraction b
// give the status: searching until b*N samples meet it, then tracking, lost when fewer do.
// Re-initialisation hints (an epipolar line, or a point with covariance) move a fraction of
// the samples there; the rest keep propagating.
//
// Interface + nested Params + factory, as OpenCV's trackers. Lifecycle: create() with
// parameters and models, optionally initAround() a known position, then update() once
// per frame; reset() starts searching again. Pure computation on frames (no I/O, no
// threads); one instance is used by one thread at a time. Bad input (empty frames, bad
// hints) is a result, not an exception; only create()/setModels() reject bad models.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/target_model.hpp"

namespace roomcast::tracking {

enum class TrackStatus { Searching, Tracking, Lost };
const char* toString(TrackStatus status);  // "searching", "tracking", "lost"

struct EllipseState {
  double x = 0, y = 0;    // centre, px
  double vx = 0, vy = 0;  // px per frame
  double hx = 0, hy = 0;  // half axes, px
  double scale_rate = 0;  // relative change of the half axes per frame
  Ellipse ellipse() const { return {x, y, hx, hy}; }
};

// A cluster of samples: its weighted mean and total (normalised) weight.
struct Hypothesis {
  double x = 0, y = 0, hx = 0, hy = 0;
  double weight = 0;  // [0, 1]
  double rho = 0;     // Bhattacharyya coefficient of the cluster mean vs the best model
};

struct ModelScore {
  std::string view;
  double rho = 0;           // E[S] vs this model
  double rho_smoothed = 0;  // temporally smoothed
  double threshold = 0;     // appearance threshold mu + k sigma of this model
};

struct TrackResult {
  bool frame_ok = false;  // false: the frame was unusable (see error), the state is unchanged
  std::string error;
  TrackStatus status = TrackStatus::Searching;
  EllipseState estimate;               // E[S]
  std::vector<Hypothesis> hypotheses;  // heaviest first, at most Params::max_hypotheses
  std::vector<ModelScore> scores;      // one per model, in model order
  int best_model = -1;                 // index into scores (highest smoothed rho)
  std::string best_view;
  double threshold = 0;             // appearance threshold of the best model
  double found_fraction = 0;        // fraction of samples meeting the appearance condition
  bool hint_applied = false;        // a reinit hint was used for this frame
  double template_ncc = 0;          // NCC of E[S] against the template (0: no template yet)
  bool correlation_locked = false;  // the layout cue holds the target (E[S] is its box)
  double correlation_psr = 0;       // its peak-to-sidelobe ratio on this frame (0: not locked)
  double update_ms = 0;             // time spent in update()
  std::int64_t frame_index = 0;     // frames seen by this tracker, from 0
};

class Tracker {
 public:
  struct Params {
    int num_particles = 200;
    double weight_sigma = 0.1;       // pi ~ exp(-(1 - rho) / (2 sigma^2))
    double noise_position_px = 4.0;  // std per frame
    double noise_velocity_px = 1.5;
    double noise_axes_px = 0.8;
    double noise_scale_rate = 0.01;
    double kickoff_fraction = 0.1;      // b
    double appearance_k_sigma = 2.0;    // k in rho > mu + k sigma
    double appearance_min_rho = 0.5;    // ... and rho > this (beyond the paper, see README)
    HistogramLayout layout;             // 8x8x8 bgr
    double adapt_alpha = 0.0;           // q <- (1 - alpha) q + alpha p(E[S]); 0 = off
    double adapt_min_rho = 0.8;         // ... only while rho(E[S]) is above this
    bool adapt_front = false;           // the front model stays fixed for view selection
    double similarity_smoothing = 0.7;  // rho~ <- s rho~ + (1 - s) rho, per model
    double search_fraction = 0.1;       // while searching or lost: samples redrawn per frame
    // ... and while tracking: a look elsewhere, so that a filter that settled on a look-alike
    // while the target was hidden moves over when the better match comes back. With 0.05
    // (10 of 200 samples, about 4 of them on a head-sized blob at the enrolled size) the true
    // head, already scoring 0.07 above the look-alike, waited 10-30 frames for a sample.
    double tracking_search_fraction = 0.2;
    // Where those search samples go: this fraction is drawn from a colour proposal (a coarse
    // back-projection of the models' ratio histogram over the frame, smoothed to the head's
    // size, so the samples land on target-coloured blobs), the rest uniformly over the image.
    // A uniform sample lands on a 12x18 px head in a 640x480 frame about once in 300 draws,
    // so a filter that settled on a look-alike while the target was hidden did not move back
    // for hundreds of frames. 0 = uniform only (the paper).
    double search_proposal_fraction = 0.8;
    int proposal_step_px = 4;  // cell of the proposal map
    // Centre-surround weighting (beyond the paper): a sample's weight uses
    // rho - surround_weight * rho(ring 1 <= r < surround_scale)^2, so an ellipse that has
    // shrunk inside the head, whose ring still looks like the target, loses to the one that
    // fits (squared: the ring of a well-fitted head, rho ~0.3, costs little, so a look-alike
    // against a plain wall does not outscore it). 0 = the paper's plain rho. The appearance
    // condition and reported rho are plain. After initAround() the ring's rho at the given
    // ellipse is the baseline: only rho^2 above its square costs (a real target's ring holds
    // target colours of its own: long hair below a face, the corners of a walking body, and
    // penalising them grew the ellipse onto the background).
    double surround_weight = 0.5;
    double surround_scale = 1.5;
    // Background-weighted histograms for the sample weights (CBWH, Ning et al. 2012): v_u =
    // min(1, o*/o_u) from the histogram o of the target's surround, applied to the model and
    // to every candidate, so colours common around the target (a white shirt below a face, a
    // wall) count less and rho drops faster off the target. The surround is the ring
    // 1 <= r < background_scale of the initAround() ellipse(s), else the whole first frame.
    // 0 = off, 1 = the paper's weights (blended in between). Reported rho, the appearance
    // condition and view selection use the plain histograms.
    double background_weighting = 0.0;
    double background_scale = 2.0;
    // Surround against the background (beyond the paper): a sample's weight also loses
    // w * max(0, rho(ring, model) - rho(ring, background)), with the background histogram of
    // background_weighting's surround. A ring that looks more like the target than like the
    // background means the ellipse sits inside the target (shrunk onto the torso or the
    // face); unlike surround_weight this still works where the background resembles the
    // target (a dark pedestrian on shaded ground). 0 = off.
    double surround_background_weight = 0.5;
    // Template cue (beyond the paper): a grey-level template of the target's box, 12x12 cells
    // over 2 hx x 2 hy (the corners hold the outline against the background), compared by
    // zero-mean normalized correlation; a view's score gains template_weight * (ncc - 1) on
    // top of its colour score. Colour alone has no layout: an ellipse that slid onto the torso
    // of a pedestrian scores as well as the right one, a skin-coloured box outscores a head
    // that turned away, and a change of exposure moves every histogram; NCC sees the layout
    // and is blind to gain and offset. One template per model (view), taken the first time
    // that model is best (from the initAround() ellipse, else from E[S] while tracking; a
    // view without a template is judged on colour alone), adapted as t <- (1 - alpha) t +
    // alpha p(E[S]) while it is best, tracking and ncc(E[S]) > template_adapt_min_ncc. Used
    // only while tracking (a stale template must not hinder the search). 0 = off, the default:
    // it lifts OTB Girl and Crossing but lowers the synthetic classroom (see README).
    double template_weight = 0.0;
    double template_adapt_alpha = 0.02;
    double template_adapt_min_ncc = 0.3;
    // A model that carries an enrolled grey template (TargetModel::grey_template, written by
    // makeTargetModel(), so by roomcast-enroll and the eval) starts with it instead of taking
    // one at run time; views without one still take theirs at run time. false: ignore them.
    bool template_use_enrolled = true;
    // Layout cue (beyond the paper; correlation_filter.hpp): a correlation filter on gradient
    // orientations, grey and Lab a/b over a window 2.5 times the target's box, learned online
    // at correlation_learning_rate (0 = off; the default 0.02 lifts OTB Girl and Crossing from
    // 0.58 and 0.33 to 1.0, where colour alone loses a head that turned away, at about 1.5
    // times the time per update; see README). It is off while the template cue is on
    // (template_weight > 0): the two layout cues exclude each other. It
    // locks at once on a single initAround() ellipse that meets the appearance condition, else
    // where the colour filter has tracked the target for correlation_lock_frames frames in a
    // row with rho within correlation_rho_margin of the rho at the first lock, within reach of
    // where the lock last held it (its box's diagonal plus correlation_reach_rate box widths
    // per frame since), in the shape the lock last had. While locked, E[S] is its box,
    // correlation_sample_fraction of the samples are drawn there (rho and the best view come
    // from the others) and the status is tracking; it tries three scales on
    // every correlation_scale_every-th frame, learns on every correlation_learn_every-th frame
    // while its peak-to-sidelobe ratio is >= correlation_learn_psr, and lets go below
    // correlation_min_psr or when its box looks less like every model than the mean background
    // ellipse. A cluster of samples elsewhere with rho that near the first lock's and
    // correlation_takeover_margin more of the weight than the locked box, for
    // correlation_lock_frames frames, takes the lock (at the cluster's size, in the lock's
    // shape); one that looks more like the target than
    // the first lock did (by correlation_rho_margin) releases it at once (that lock was on a
    // look-alike), and so does an editor's hint whose line or point misses the locked box by
    // more than 3 sigma. Colour still gives rho, the best view and the appearance condition.
    double correlation_learning_rate = 0.02;
    int correlation_lock_frames = 3;
    double correlation_sample_fraction = 0.25;
    double correlation_min_psr = 5.0;
    double correlation_learn_psr = 8.0;
    double correlation_rho_margin = 0.05;
    double correlation_takeover_margin = 0.2;  // 0 = the lock is never taken over
    double correlation_reach_rate = 0.05;      // relock reach, box widths per frame (0 = any)
    int correlation_scale_every = 3;           // the three scales on every k-th frame, else one
    int correlation_learn_every = 2;           // learn on every k-th frame (sparse updates, as ECO)
    // A young lock's size (beyond the paper): in its first correlation_resize_frames frames, a
    // lock that did not start on an initAround() ellipse starts again where the colour filter
    // is (the mean of the samples the lock did not draw), at its size sqrt(hx hy), in the
    // lock's own shape, when that size has differed from the box's by more than the factor
    // correlation_resize_ratio for correlation_lock_frames frames in a row (and that mean lies
    // within half the box's larger side of its centre). A relock on a head
    // that is still coming out from behind an occluder starts on its visible part, and the
    // scale search follows a size that changes a little per frame, not a box 30 % too small
    // (see README). 0 frames = off.
    int correlation_resize_frames = 30;
    double correlation_resize_ratio = 1.2;
    double velocity_damping = 0.9;     // v <- damping * v + noise
    int background_frames = 1;         // frames that measure mu, sigma at start-up
    int max_pixels_per_ellipse = 400;  // larger ellipses are subsampled
    double min_axis_px = 3.0;
    double max_axis_fraction = 0.5;  // half axes at most this fraction of the image side
    double max_aspect = 2.5;         // hy/hx and hx/hy at most this
    // Half axes stay within [1/k, k] times the models' enrolled axes (k = 0: no limit), so the
    // ellipse can neither shrink onto a small patch of the right colour nor swallow the body.
    double scale_range = 2.0;
    double min_visible_fraction = 0.35;  // less kernel mass inside the image: rho = 0
    int max_hypotheses = 5;
    std::uint64_t seed = 0x5eed;
  };

  // Throws std::invalid_argument naming the problem when the models do not fit the params
  // (empty set, other bin layout, bad histogram) or the params are out of range.
  static std::unique_ptr<Tracker> create(const Params& params, std::vector<TargetModel> models);
  // "" when create() would accept these.
  static std::string validate(const Params& params, const std::vector<TargetModel>& models);

  virtual ~Tracker() = default;

  // Replaces the models (e.g. a new WorkerConfig) and keeps the samples. On error returns
  // the reason and changes nothing.
  virtual std::string setModels(std::vector<TargetModel> models) = 0;
  virtual const std::vector<TargetModel>& models() const = 0;
  virtual const Params& params() const = 0;

  // Forget the target: the next update() spreads the samples over the whole image (sizes
  // around the models' enrolled axes) and measures the background again.
  virtual void reset() = 0;
  // Like reset(), but the next update() spreads the samples around the given ellipses
  // (Gaussian, `position_sigma_px`, axes with 10 % spread). False for malformed input.
  virtual bool initAround(const std::vector<Ellipse>& positions, double position_sigma_px) = 0;

  // Reinit hints, used by the next update(): a `fraction` of the samples is redrawn along
  // the line a x + b y + c = 0 (within the image, Gaussian `sigma_px` across it) or around
  // `point` with covariance `cov` (px^2); the rest keep propagating. `axes` is the expected
  // head size (0 = keep the current estimate's). False (and ignored) for NaN/inf values, a
  // degenerate line, a covariance that is not positive semi-definite or a fraction outside
  // (0, 1].
  virtual bool hintLine(double a, double b, double c, double sigma_px, double fraction,
                        cv::Size2d axes = {}) = 0;
  virtual bool hintPoint(cv::Point2d point, cv::Matx22d cov, double fraction,
                         cv::Size2d axes = {}) = 0;

  // One frame (CV_8UC3 BGR; CV_8UC1 and CV_8UC4 are converted).
  virtual TrackResult update(const cv::Mat& frame) = 0;

  virtual TrackStatus status() const = 0;
  // Samples and their weights after the last update (for drawing and tests).
  virtual const std::vector<EllipseState>& particles() const = 0;
  virtual const std::vector<double>& weights() const = 0;
};

}  // namespace roomcast::tracking

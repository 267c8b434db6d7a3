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

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/tracker_param_table.hpp"
#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/geometry_prior.hpp"
#include "roomcast/tracking/person_detections.hpp"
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
  // With a geometry prior: 3-D distance (m) from E[S] to the nearest place a head can be
  // (0: a plausible head; see GeometryPrior); -1 without a prior.
  double geometry_distance_m = -1;
  // Motion evidence (MotionEvidence, motion_evidence_width_px): the foreground fraction of
  // E[S]'s head and body boxes, -1 when the cue is off or unavailable this frame (warming up,
  // the camera moved); seconds since E[S] last had evidence (>= evidence_min_fraction; 0
  // while unavailable); whether the status was held at searching for the lack of it.
  // With person detections (setDetections(), detector_hold_s): person_evidence is the larger
  // of the motion fraction and the detector's evidence; detector_evidence is the latter alone
  // (1: a detected person's head is at E[S], 0: none is; -1: no fresh detections).
  double person_evidence = -1;
  double detector_evidence = -1;
  double evidence_age_s = 0;
  bool evidence_timed_out = false;
  double update_ms = 0;          // time spent in update()
  std::int64_t frame_index = 0;  // frames seen by this tracker, from 0
};

class Tracker {
 public:
  // One member per row of common's tracker parameter table (tracker_param_table.hpp, where
  // each is explained: name, type, default, range, unit, wire field), so every member is a key
  // of the room file's tracker: section and travels to the workers; the table's
  // bins_per_channel and color_space are `layout`.
  struct Params {
#define ROOMCAST_TRACKER_PARAMS_MEMBER(name, type, def, ...) type name = def;
    ROOMCAST_TRACKER_MEMBER_PARAMS(ROOMCAST_TRACKER_PARAMS_MEMBER)
#undef ROOMCAST_TRACKER_PARAMS_MEMBER
    HistogramLayout layout;  // 8x8x8 bgr

    bool operator==(const Params&) const = default;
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

  // The camera's geometry (calibration and where a head can be in the room): every sample's
  // weight gains the prior's log weight from the next update() on. nullopt: none.
  virtual void setGeometry(std::optional<GeometryPrior> prior) = 0;

  // The newest run of a person detector (PersonDetector, usually on another thread, so of an
  // earlier frame; `detections.time_s` on update()'s clock): from the next update() on, a
  // sample or E[S] at a detected person's head has person evidence, for detector_hold_s after
  // that frame. Detections add evidence; their absence is judged only where the motion cue
  // is available. Detections of another frame size are ignored.
  virtual void setDetections(PersonDetections detections) = 0;

  // One frame (CV_8UC3 BGR; CV_8UC1 and CV_8UC4 are converted) captured at `time_s` (any
  // clock in seconds, increasing: the evidence timeout and the background's learning run on
  // it; NaN: kDefaultFramePeriodS after the previous frame).
  virtual TrackResult update(const cv::Mat& frame, double time_s) = 0;
  // The same, for frames kDefaultFramePeriodS apart.
  TrackResult update(const cv::Mat& frame) {
    return update(frame, std::nan(""));
  }
  static constexpr double kDefaultFramePeriodS = 1.0 / 30.0;

  virtual TrackStatus status() const = 0;
  // The person evidence of the last update() at `e` (frame px), [0, 1]: the larger of the
  // motion cue (the foreground fraction of its head and body boxes) and the person detector's
  // fresh detections; -1 when neither is available on that frame.
  virtual double personEvidenceAt(const Ellipse& e) const = 0;
  // Samples and their weights after the last update (for drawing and tests).
  virtual const std::vector<EllipseState>& particles() const = 0;
  virtual const std::vector<double>& weights() const = 0;
};

}  // namespace roomcast::tracking

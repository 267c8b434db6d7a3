#pragma once
// CorrelationLock: when the tracker's layout cue (CorrelationFilter, Params::correlation_*)
// holds the target, and what it does then. It locks at once on a single initAround() ellipse
// that meets the appearance condition, else where the colour filter has found the target for
// correlation_lock_frames frames in a row with rho within correlation_rho_margin of the rho at
// the first lock and within reach of where the lock last held it, in the shape the lock last
// had. While locked, follow() finds the target around the last box (the tracker draws a
// fraction of its samples there and takes the box as E[S]), and learn() learns the target while
// the match is clear, lets go of a box that looks less like every model than the mean
// background ellipse, restarts a young lock at the colour filter's size when the two disagree
// (correlation_resize_*), and hands the lock to a cluster of samples elsewhere that holds
// correlation_takeover_margin more of the weight (or lets go at once when that cluster looks
// clearly more like the target than the first lock did). The colour evidence it needs comes
// through Evidence, which the tracker implements. Lifecycle: constructed with the tracker's
// parameters; per frame follow() (while locked) before the samples are scored, learn() after
// the estimate and hypotheses; reset() with the tracker's. Pure computation, one thread.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/correlation_filter.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class CorrelationLock {
 public:
  // The colour filter's view of an ellipse on the current frame.
  class Evidence {
   public:
    virtual ~Evidence() = default;
    // Makes the frame's bins under `e` (and its ring) current.
    virtual void cover(const Ellipse& e) = 0;
    // rho of every model at `e` on the bins as they are, valid until the next call.
    virtual const std::vector<double>& rhoAt(const Ellipse& e) = 0;
  };

  // What learn() needs of this frame from the colour filter.
  struct Frame {
    std::int64_t index = 0;     // the tracker's frame index
    double rho = 0;             // best rho over the models at the colour estimate
    bool colour_found = false;  // b N samples meet the condition and rho > its threshold
    Ellipse colour;             // the colour filter's estimate (the lock's samples left out)
    Ellipse estimate;           // E[S] (the box's when locked)
    const std::vector<EllipseState>* samples = nullptr;
    const std::vector<double>* weights = nullptr;
    const std::vector<Hypothesis>* hypotheses = nullptr;
    const std::vector<double>* mu = nullptr;          // per model, background mean rho
    const std::vector<double>* thresholds = nullptr;  // per model, appearance threshold
  };

  struct Outcome {
    bool locked = false;     // TrackResult::correlation_locked
    double psr = 0;          // TrackResult::correlation_psr
    bool restarted = false;  // the box moved (a young lock's resize): E[S] is box() again
  };

  explicit CorrelationLock(const Tracker::Params& params);

  // The lock is in use: correlation_learning_rate > 0 and the template cue off (the two layout
  // cues exclude each other: a lock learnt at run time would hold a look-alike against the
  // template cue's enrolled layout, which moves the samples only a few at a time).
  bool enabled() const { return enabled_; }
  bool locked() const { return locked_; }
  const cv::Rect2d& box() const { return box_; }
  const cv::Point2d& velocity() const { return velocity_; }
  double referenceRho() const { return ref_rho_; }  // rho at the first lock (0: none yet)

  // Forget the lock, where it held and its reference rho (the tracker's reset()).
  void reset();
  // Lock on `e` on the next learn() if it meets the appearance condition (one initAround()
  // ellipse).
  void lockOnNext(const Ellipse& e);
  // Let go and forget where the lock held (the relock may be anywhere), with `reference` also
  // the first lock's rho (it was taken on a look-alike).
  void forget(bool reference);

  // While locked: the target around the last box on `bgr` (three scales on every
  // correlation_scale_every-th frame). False when the lock let go: no clear peak, or less than
  // exit_visible_fraction of the box inside the image (exited() is then true).
  bool follow(const cv::Mat& bgr, std::int64_t frame_index);
  // The last follow() let go because the target was leaving the image.
  bool exited() const { return exited_; }
  // E[S] while locked: the box, its motion and scale change.
  void writeEstimate(EllipseState& s) const;
  // The lock's decisions after the frame's estimate (see the class comment).
  Outcome learn(const cv::Mat& bgr, const Frame& frame, Evidence& evidence);

 private:
  void unlock();
  bool resizeYoung(const cv::Mat& bgr, const Ellipse& colour, std::int64_t frame_index);
  static Ellipse ellipseOf(const cv::Rect2d& box) {
    return {box.x + box.width / 2, box.y + box.height / 2, box.width / 2, box.height / 2};
  }

  Tracker::Params params_;
  bool enabled_ = false;
  CorrelationFilter filter_;
  bool locked_ = false;
  bool lock_on_init_ = false;  // lock on init_ on the next learn()
  bool exited_ = false;        // the last follow() let go at the image's edge
  Ellipse init_;
  int support_ = 0;                // frames in a row the colour filter has found the target
  int takeover_ = 0;               // frames in a row a cluster elsewhere took the weight
  int resize_ = 0;                 // frames in a row the colour size differed (young lock)
  std::int64_t young_until_ = -1;  // the lock may take the colour size until this frame
  double ref_rho_ = 0;             // rho at the first lock (0: never locked since reset())
  cv::Rect2d last_box_;            // the box on the last frame the lock held
  std::int64_t last_frame_ = 0;
  cv::Rect2d box_;
  cv::Point2d velocity_;
  CorrelationFilter::Detection det_;
};

}  // namespace roomcast::tracking

#include "roomcast/tracking/correlation_lock.hpp"

#include <algorithm>
#include <cmath>

namespace roomcast::tracking {
namespace {

CorrelationFilter::Params filterParams(const Tracker::Params& p) {
  CorrelationFilter::Params c;
  c.learning_rate = p.correlation_learning_rate;
  return c;
}

double maxOf(const std::vector<double>& v) {
  return *std::max_element(v.begin(), v.end());
}

}  // namespace

CorrelationLock::CorrelationLock(const Tracker::Params& params)
    : params_(params),
      enabled_(params.correlation_learning_rate > 0 && !(params.template_weight > 0)),
      filter_(filterParams(params)) {}

void CorrelationLock::unlock() {
  locked_ = false;
  exited_ = false;
  support_ = 0;
  takeover_ = 0;
  filter_.clear();
}

void CorrelationLock::reset() {
  unlock();
  lock_on_init_ = false;
  ref_rho_ = 0;
  last_box_ = {};
  last_frame_ = 0;
}

void CorrelationLock::lockOnNext(const Ellipse& e) {
  lock_on_init_ = true;
  init_ = e;
}

void CorrelationLock::forget(bool reference) {
  unlock();
  last_box_ = {};
  if (reference) ref_rho_ = 0;
}

// The samples the tracker draws at the box keep the colour filter with the target, so that it
// takes over where the lock is lost (psr below correlation_min_psr: the target is hidden or has
// changed faster than the filter learns).
bool CorrelationLock::follow(const cv::Mat& bgr, std::int64_t frame_index) {
  // The three scales every correlation_scale_every frames (the size changes slowly).
  det_ = filter_.detect(bgr, box_, frame_index % params_.correlation_scale_every == 0);
  if (!det_.ok || det_.psr < params_.correlation_min_psr) {
    unlock();
    return false;
  }
  // A box mostly outside the image holds a target that is leaving it: what the filter still
  // matches there is the edge's background (and, once he is out, whatever stays).
  const cv::Rect2d in = det_.box & cv::Rect2d(0, 0, bgr.cols, bgr.rows);
  if (det_.box.area() > 0 && in.area() < params_.exit_visible_fraction * det_.box.area()) {
    unlock();
    exited_ = true;
    return false;
  }
  velocity_ = {det_.box.x + det_.box.width / 2 - (box_.x + box_.width / 2),
               det_.box.y + det_.box.height / 2 - (box_.y + box_.height / 2)};
  box_ = det_.box;
  return true;
}

// While locked, E[S] is the filter's box: colour alone shrinks the ellipse onto the face and
// leaves a head that turned away for a skin-coloured patch.
void CorrelationLock::writeEstimate(EllipseState& s) const {
  s.x = box_.x + box_.width / 2;
  s.y = box_.y + box_.height / 2;
  s.hx = box_.width / 2;
  s.hy = box_.height / 2;
  s.vx = velocity_.x;
  s.vy = velocity_.y;
  s.scale_rate = det_.scale - 1.0;
}

// A look-alike the colour filter settled on while the target was hidden should not get the
// lock (it would keep it when the target comes back): hence the reach and the reference rho.
// The reference also stops a head that turned away (rho 0.2-0.3 on OTB Girl) from losing its
// lock to a patch of the face's colour (0.78) that colour alone prefers. A takeover uses the
// colour filter's own judgement (the samples' weights, surround terms included).
CorrelationLock::Outcome CorrelationLock::learn(const cv::Mat& bgr, const Frame& f,
                                                Evidence& evidence) {
  Outcome out;
  if (!enabled_) return out;
  const double rho = f.rho;
  const double ref = ref_rho_ - params_.correlation_rho_margin;
  const Hypothesis* takeover = nullptr;
  if (locked_ && params_.correlation_takeover_margin > 0) {
    const double cx = box_.x + box_.width / 2, cy = box_.y + box_.height / 2;
    const double near = std::max(box_.width, box_.height) / 2;
    const std::vector<EllipseState>& samples = *f.samples;
    const std::vector<double>& weights = *f.weights;
    double here = 0;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (std::hypot(samples[i].x - cx, samples[i].y - cy) <= near) here += weights[i];
    const Hypothesis* better = nullptr;
    bool clearly = false;
    for (const Hypothesis& h : *f.hypotheses)
      if (std::hypot(h.x - cx, h.y - cy) > near && h.rho >= ref &&
          h.weight >= here + params_.correlation_takeover_margin) {
        better = &h;
        // Looks more like the target than the box at the first lock did: that lock was on a
        // look-alike, and so was its reference.
        clearly = h.rho >= ref_rho_ + params_.correlation_rho_margin;
        break;
      }
    if (clearly) {
      // Let go and forget it: the colour filter goes to the target at once, and the lock
      // follows where it has settled (and with the size the ring terms give).
      forget(true);
      return out;
    }
    takeover_ = better ? takeover_ + 1 : 0;
    if (takeover_ >= params_.correlation_lock_frames) takeover = better;
  }
  if (locked_ && !takeover) {
    // A box that looks less like every model than the background does on average is not the
    // target (an occluder the filter has started to learn): let go, do not learn it.
    const Ellipse at_box = ellipseOf(box_);
    evidence.cover(at_box);
    const std::vector<double>& box_rho = evidence.rhoAt(at_box);
    bool like_target = false;
    for (std::size_t m = 0; m < box_rho.size(); ++m)
      if (box_rho[m] >= (*f.mu)[m]) like_target = true;
    if (!like_target) {
      unlock();
      return out;
    }
    const double psr = det_.psr;
    if (resizeYoung(bgr, f.colour, f.index)) {
      out.locked = locked_;
      out.psr = locked_ ? psr : 0;
      out.restarted = locked_;
      return out;
    }
    last_box_ = box_;
    last_frame_ = f.index;
    if (det_.psr >= params_.correlation_learn_psr && f.index % params_.correlation_learn_every == 0)
      filter_.update(bgr, det_);  // box_ is its box
    out.psr = det_.psr;
    out.locked = true;
    return out;
  }
  const bool from_init = lock_on_init_;
  lock_on_init_ = false;
  Ellipse at = f.estimate;
  double init_rho = 0;
  if (from_init) {
    // Only on an ellipse that meets the appearance condition: a start on the background would
    // be held and reported as tracking.
    at = init_;
    const std::vector<double>& rho_init = evidence.rhoAt(at);
    bool looks = false;
    for (std::size_t m = 0; m < rho_init.size(); ++m)
      looks = looks || rho_init[m] > (*f.thresholds)[m];
    if (!looks) return out;
    init_rho = maxOf(rho_init);
  } else if (takeover) {
    // At the cluster's size (the lock's shape is applied below): the lock may have held a
    // look-alike or an occluder of another size while the target was away.
    at = {takeover->x, takeover->y, takeover->hx, takeover->hy};
  } else {
    // Where the target can have gone since the lock last held it, at most
    // correlation_reach_rate box widths per frame.
    const double reach = std::hypot(last_box_.width, last_box_.height) +
                         params_.correlation_reach_rate * last_box_.width * (f.index - last_frame_);
    const bool reachable = params_.correlation_reach_rate <= 0 || last_box_.area() <= 0 ||
                           std::hypot(at.x - (last_box_.x + last_box_.width / 2),
                                      at.y - (last_box_.y + last_box_.height / 2)) <= reach;
    const bool colour_found = f.colour_found && (ref_rho_ <= 0 || rho >= ref) && reachable;
    support_ = colour_found ? support_ + 1 : 0;
    if (support_ < params_.correlation_lock_frames) return out;
  }
  if (!from_init && last_box_.area() > 0) {
    // The filter's box keeps its shape: relock with the shape the lock last had (a colour
    // ellipse that has not settled yet is often too narrow), at the colour filter's size.
    const double s = std::sqrt(at.hx * at.hy);
    const double aspect = std::sqrt(last_box_.height / last_box_.width);
    at.hx = s / aspect;
    at.hy = s * aspect;
  }
  box_ = {at.x - at.hx, at.y - at.hy, 2 * at.hx, 2 * at.hy};
  velocity_ = {0, 0};
  locked_ = filter_.init(bgr, box_);
  support_ = 0;
  takeover_ = 0;
  resize_ = 0;
  young_until_ = from_init ? -1 : f.index + params_.correlation_resize_frames;
  det_ = {};
  if (locked_ && (from_init || ref_rho_ <= 0))
    ref_rho_ = from_init ? init_rho : maxOf(evidence.rhoAt(at));
  out.locked = locked_;
  return out;
}

// A young lock whose size the colour filter has disagreed with for correlation_lock_frames
// frames in a row starts again where the colour filter is, at its size, in the lock's shape
// (see Params::correlation_resize_frames). True when it did (or could not, and let go).
bool CorrelationLock::resizeYoung(const cv::Mat& bgr, const Ellipse& colour,
                                  std::int64_t frame_index) {
  if (frame_index > young_until_) return false;
  const double ratio = std::sqrt(colour.hx * colour.hy / (box_.width / 2 * box_.height / 2));
  const double limit = params_.correlation_resize_ratio;
  // Only a colour estimate over the box: one between two clusters (the target and a
  // look-alike) is no size of either.
  const bool over_box =
      std::hypot(colour.x - (box_.x + box_.width / 2), colour.y - (box_.y + box_.height / 2)) <=
      std::max(box_.width, box_.height) / 2;
  resize_ =
      over_box && std::isfinite(ratio) && (ratio > limit || ratio * limit < 1) ? resize_ + 1 : 0;
  if (resize_ < params_.correlation_lock_frames) return false;
  const double w = box_.width * ratio, h = box_.height * ratio;
  const cv::Rect2d box = {colour.x - w / 2, colour.y - h / 2, w, h};
  resize_ = 0;
  if (!filter_.init(bgr, box)) {  // not a box the filter takes (init() has cleared it)
    unlock();
    return true;
  }
  box_ = box;
  det_ = {};
  last_box_ = box_;
  last_frame_ = frame_index;
  return true;
}

}  // namespace roomcast::tracking

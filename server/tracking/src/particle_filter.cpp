#include "particle_filter.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

ParticleFilter::ParticleFilter(const Params& params, std::vector<TargetModel> models)
    : params_(params),
      rng_(params.seed),
      hist_(params.layout.size(), params.max_pixels_per_ellipse),
      proposal_(params.layout),
      tiles_(params.layout),
      background_(params),
      template_(params),
      lock_(params),
      motion_(params) {
  installModels(std::move(models));
  particles_.resize(params_.num_particles);
  scratch_.resize(params_.num_particles);
  weights_.assign(params_.num_particles, 1.0 / params_.num_particles);
  fresh_.assign(params_.num_particles, 0);
  cumulative_.resize(params_.num_particles);
  evidence_factor_.assign(params_.num_particles, 1.0);
}

std::string ParticleFilter::setModels(std::vector<TargetModel> models) {
  if (std::string err = checkModels(models, params_.layout); !err.empty()) return err;
  const bool same_views =
      models.size() == models_.size() &&
      std::equal(models.begin(), models.end(), models_.begin(),
                 [](const TargetModel& a, const TargetModel& b) { return a.view == b.view; });
  installModels(std::move(models));
  if (!same_views) {
    // Thresholds are per model: measure the background again on the next frame.
    background_.resetStatistics(models_.size());
    smoothed_.clear();
    template_.clear();  // per view
  }
  return "";
}

void ParticleFilter::reset() {
  pending_init_ = Init::WholeImage;
  init_positions_.clear();
  hint_.reset();
  status_ = TrackStatus::Searching;
  smoothed_.clear();
  have_good_ = false;
  proposal_.clear();
  background_.measureRingBaseNext(false);
  template_.clear();
  template_.takeFromInitNext(false);
  lock_.reset();
  evidence_age_s_ = 0;  // the background model is the camera's: kept
  spread_next_ = false;
  exited_ = false;
  have_last_box_ = false;
  background_.resetStatistics(models_.size());
  background_.resetHistogram(models_);
}

bool ParticleFilter::initAround(const std::vector<Ellipse>& positions, double position_sigma_px) {
  if (positions.empty() || !std::isfinite(position_sigma_px) || position_sigma_px < 0) return false;
  for (const auto& e : positions)
    if (!wellFormed(e, 0.5)) return false;
  reset();
  pending_init_ = Init::Around;
  background_.measureRingBaseNext(true);
  template_.takeFromInitNext(true);
  if (positions.size() == 1) lock_.lockOnNext(positions[0]);
  init_positions_ = positions;
  init_sigma_ = position_sigma_px;
  return true;
}

bool ParticleFilter::hintLine(double a, double b, double c, double sigma_px, double fraction,
                              cv::Size2d axes) {
  std::optional<ReinitHint> h = ReinitHint::line(a, b, c, sigma_px, fraction, axes);
  if (!h) return false;
  hint_ = h;
  return true;
}

bool ParticleFilter::hintPoint(cv::Point2d point, cv::Matx22d cov, double fraction,
                               cv::Size2d axes) {
  std::optional<ReinitHint> h = ReinitHint::point(point, cov, fraction, axes);
  if (!h) return false;
  hint_ = h;
  return true;
}

TrackResult ParticleFilter::update(const cv::Mat& frame, double time_s) {
  const auto t0 = std::chrono::steady_clock::now();
  const cv::Mat* bgr = &frame;
  if (frame.empty()) return unusable("empty frame");
  if (frame.depth() != CV_8U) return unusable("unsupported frame depth (need 8-bit)");
  if (frame.channels() == 1) {
    cv::cvtColor(frame, converted_, cv::COLOR_GRAY2BGR);
    bgr = &converted_;
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, converted_, cv::COLOR_BGRA2BGR);
    bgr = &converted_;
  } else if (frame.channels() != 3) {
    return unusable("unsupported number of channels");
  }
  if (frame.cols < 4 || frame.rows < 4) return unusable("frame smaller than 4x4");

  if (bgr->size() != size_) {
    if (!size_.empty() && pending_init_ == Init::None) reset();  // new geometry: start over
    size_ = bgr->size();
  }
  frame_ = bgr;
  updateMotion(*bgr, time_s);

  TrackResult result;
  result.frame_ok = true;
  const int n = params_.num_particles;
  std::fill(fresh_.begin(), fresh_.end(), 0);
  if (pending_init_ != Init::None) {
    if (pending_init_ == Init::WholeImage) buildProposal(*bgr);
    initialise();
  } else if (spread_next_) {
    // A lock without evidence let go: search the whole image again (the background's
    // statistics and the thresholds are kept, they are the camera's, not the lock's).
    spread_next_ = false;
    buildProposal(*bgr);
    for (int i = 0; i < n; ++i) {
      drawSearch(particles_[i]);
      fresh_[i] = 1;
    }
    std::fill(weights_.begin(), weights_.end(), 1.0 / n);
  } else {
    resample();
    // A lock let go for the lack of evidence still sits on its look-alike: it looks elsewhere
    // at least as much as a tracking filter does (at search_fraction alone a person walking
    // into the view took 22 frames to be found; classroom seed 8, cam2).
    const double search = status_ == TrackStatus::Tracking ? params_.tracking_search_fraction
                          : last_.evidence_timed_out
                              ? std::max(params_.search_fraction, params_.tracking_search_fraction)
                              : params_.search_fraction;
    if (search > 0) {
      const int k = static_cast<int>(std::lround(search * n));
      // While tracking, the few look-elsewhere samples reuse the map for a few frames.
      if (k > 0 && (status_ != TrackStatus::Tracking || !proposal_.ready() ||
                    frame_index_ % kProposalEveryTracking == 0))
        buildProposal(*bgr);
      for (int i : pickDistinct(k)) {
        drawSearch(particles_[i]);
        fresh_[i] = 1;
      }
    }
    if (hint_) {
      result.hint_applied = applyHint();
      // The editor sends hints to a camera that it thinks has lost the target or holds a
      // look-alike: a lock the hint disagrees with lets go, and the relock may be anywhere.
      if (result.hint_applied && lock_.locked() && hint_->misses(lock_.box())) lock_.forget(false);
    }
    for (int i = 0; i < n; ++i)
      if (!fresh_[i]) propagate(particles_[i]);
    if (lock_.locked()) {
      if (lock_.follow(*bgr, frame_index_))
        drawAtLock();
      else if (lock_.exited())
        exited_ = true;
    }
  }
  hint_.reset();

  convertBins(*bgr);
  measure();
  estimate();
  // rho, the best view and the smoothing are the colour filter's, at its own estimate (the
  // samples the lock drew at its box left out): the editor compares cameras by front rho
  // within a few hundredths, and the box, or an estimate pulled towards it, scores a head
  // that turned away otherwise than the colour filter does (docs/notes/tracking.md).
  const Ellipse colour_estimate = lock_.locked() ? colourEstimate() : estimate_.ellipse();
  cover(colour_estimate);  // E[S] may lie between clusters of samples
  scoreEstimate(result, colour_estimate);
  if (lock_.locked()) lock_.writeEstimate(estimate_);
  scoreEvidence(result);
  updateStatus(result);
  adapt(result);
  result.template_ncc = template_.update(tiles_.grey(), models_, result.best_model,
                                         status_ == TrackStatus::Tracking, estimate_.ellipse(),
                                         init_positions_.empty() ? nullptr : &init_positions_[0]);
  hypotheses(result);
  learnCorrelation(*bgr, result, colour_estimate);
  frame_ = nullptr;

  result.status = status_;
  result.estimate = estimate_;
  if (geometry_) result.geometry_distance_m = geometry_->distanceM(estimate_.ellipse());
  result.frame_index = frame_index_++;
  result.update_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  last_ = result;
  return result;
}

void ParticleFilter::installModels(std::vector<TargetModel> models) {
  models_ = std::move(models);
  sqrt_q_.clear();
  for (const auto& m : models_) sqrt_q_.push_back(sqrtHistogram(m.histogram));
  rho_models_.assign(models_.size(), 0.0);
  axis_lo_ = 0.0;
  axis_hi_ = 1e9;
  if (params_.scale_range >= 1.0) {
    double lo = 1e9, hi = 0;
    for (const auto& m : models_)
      if (m.hx_px > 0 && m.hy_px > 0) {
        lo = std::min(lo, std::min(m.hx_px, m.hy_px));
        hi = std::max(hi, std::max(m.hx_px, m.hy_px));
      }
    if (hi > 0) {
      axis_lo_ = lo / params_.scale_range;
      axis_hi_ = hi * params_.scale_range;
    }
  }
  background_.setModels(models_);
}

TrackResult ParticleFilter::unusable(const char* why) {
  TrackResult r = last_;
  r.frame_ok = false;
  r.error = why;
  r.hint_applied = false;
  r.update_ms = 0;
  return r;
}

// ---- the samples ----

// The head size to search with: the last confident estimate's, else the models'.
cv::Size2d ParticleFilter::searchAxes() const {
  if (have_good_) return {good_.hx, good_.hy};
  return enrolledAxes();
}

// The models' mean enrolled half axes (a guess from the image size without them).
cv::Size2d ParticleFilter::enrolledAxes() const {
  double hx = 0, hy = 0;
  int k = 0;
  for (const auto& m : models_)
    if (m.hx_px > 0 && m.hy_px > 0) {
      hx += m.hx_px;
      hy += m.hy_px;
      ++k;
    }
  if (k > 0) return {hx / k, hy / k};
  const double s = std::min(size_.width, size_.height) / 12.0;
  return {s, 1.25 * s};
}

void ParticleFilter::buildProposal(const cv::Mat& bgr) {
  if (params_.search_proposal_fraction <= 0 || models_.empty()) {
    proposal_.clear();
    return;
  }
  proposal_.build(bgr, models_, searchAxes(), params_.proposal_step_px);
}

void ParticleFilter::drawUniform(EllipseState& s) {
  const cv::Size2d axes = searchAxes();
  const double scale = std::exp(rng_.uniform(std::log(0.7), std::log(1.4)));
  s.x = rng_.uniform(0.0, static_cast<double>(size_.width - 1));
  s.y = rng_.uniform(0.0, static_cast<double>(size_.height - 1));
  s.vx = rng_.gaussian(params_.noise_velocity_px);
  s.vy = rng_.gaussian(params_.noise_velocity_px);
  s.hx = axes.width * scale;
  s.hy = axes.height * scale;
  s.scale_rate = 0;
  constrain(s);
}

// A search sample: from the colour proposal (search_proposal_fraction of the time), else
// uniform over the image; sizes around searchAxes() either way.
void ParticleFilter::drawSearch(EllipseState& s) {
  drawUniform(s);
  if (have_good_ && rng_.uniform(0.0, 1.0) < 0.5) {
    // Half of them with the enrolled size: the last estimate's size may be a look-alike's
    // (a smaller head further away), and a target-sized ellipse is what outscores it. Their
    // scale spans the whole range the size may take ([1/k, k], k = scale_range): a head
    // that comes back nearer the camera than where it was enrolled is 1.5x that size, and
    // with 0.7-1.6 almost no search sample fitted it while the filter held a look-alike
    // (classroom seed 2, cam2: not reacquired in the 18 frames left; docs/notes/tracking.md).
    const cv::Size2d axes = enrolledAxes();
    const double k = params_.scale_range >= 1.0 ? params_.scale_range : 0.0;
    const double lo = k > 0 ? 1.0 / k : 0.7, hi = k > 0 ? k : 1.6;
    const double scale = std::exp(rng_.uniform(std::log(lo), std::log(hi)));
    s.hx = axes.width * scale;
    s.hy = axes.height * scale;
  }
  if (params_.search_speed_widths > 0) {
    // Walking speeds for the search samples (off by default: at 0.3 widths/frame they made
    // reacquisition after an occlusion worse; docs/notes/tracking.md).
    const double v = std::max(params_.noise_velocity_px, params_.search_speed_widths * 2 * s.hx);
    s.vx = rng_.gaussian(v);
    s.vy = rng_.gaussian(v);
  }
  if (!proposal_.ready() || rng_.uniform(0.0, 1.0) >= params_.search_proposal_fraction) return;
  const cv::Point2d p = proposal_.draw(rng_);
  s.x = p.x;
  s.y = p.y;
  constrain(s);
}

void ParticleFilter::initialise() {
  const int n = params_.num_particles;
  if (pending_init_ == Init::WholeImage) {
    for (auto& s : particles_) drawSearch(s);
  } else {
    for (int i = 0; i < n; ++i) {
      const Ellipse& e = init_positions_[i % init_positions_.size()];
      EllipseState& s = particles_[i];
      const double scale = 1.0 + rng_.gaussian(0.1);
      s.x = e.x + rng_.gaussian(init_sigma_);
      s.y = e.y + rng_.gaussian(init_sigma_);
      s.vx = s.vy = 0;
      s.hx = e.hx * scale;
      s.hy = e.hy * scale;
      s.scale_rate = 0;
      constrain(s);
    }
  }
  std::fill(weights_.begin(), weights_.end(), 1.0 / n);
  pending_init_ = Init::None;
}

// k distinct sample indices, uniformly chosen (a partial Fisher-Yates shuffle).
const std::vector<int>& ParticleFilter::pickDistinct(int k) {
  const int n = params_.num_particles;
  k = std::clamp(k, 0, n);
  pick_.resize(n);
  std::iota(pick_.begin(), pick_.end(), 0);
  for (int j = 0; j < k; ++j) std::swap(pick_[j], pick_[rng_.uniform(j, n)]);
  pick_.resize(k);
  return pick_;
}

// Systematic resampling: one uniform draw, N evenly spaced pointers into the CDF.
void ParticleFilter::resample() {
  const int n = params_.num_particles;
  double acc = 0;
  for (int i = 0; i < n; ++i) cumulative_[i] = (acc += weights_[i]);
  const double step = acc / n;
  double u = rng_.uniform(0.0, step);
  int i = 0;
  for (int j = 0; j < n; ++j, u += step) {
    while (i < n - 1 && u > cumulative_[i]) ++i;
    scratch_[j] = particles_[i];
  }
  particles_.swap(scratch_);
  std::fill(weights_.begin(), weights_.end(), 1.0 / n);
}

bool ParticleFilter::applyHint() {
  ReinitHint& h = *hint_;
  if (!h.clipTo(size_)) return false;  // a line that misses the image
  cv::Size2d axes = h.axes();
  if (axes.width <= 0 || axes.height <= 0) {
    axes = have_estimate_ && wellFormed(estimate_.ellipse(), params_.min_axis_px)
               ? cv::Size2d(estimate_.hx, estimate_.hy)
               : searchAxes();
  }
  const int n = params_.num_particles;
  const int k = std::max(1, static_cast<int>(std::lround(h.fraction() * n)));
  for (int i : pickDistinct(k)) {
    EllipseState& s = particles_[i];
    const cv::Point2d p = h.draw(rng_);
    s.x = p.x;
    s.y = p.y;
    const double scale = 1.0 + rng_.gaussian(0.1);
    s.hx = axes.width * scale;
    s.hy = axes.height * scale;
    s.vx = rng_.gaussian(params_.noise_velocity_px);
    s.vy = rng_.gaussian(params_.noise_velocity_px);
    s.scale_rate = 0;
    constrain(s);
    fresh_[i] = 1;
  }
  return true;
}

// While locked, correlation_sample_fraction of the samples are drawn at the lock's box, so the
// colour filter stays with the target and takes over where the lock is lost.
void ParticleFilter::drawAtLock() {
  const cv::Rect2d& box = lock_.box();
  const cv::Point2d v = lock_.velocity();
  const int k =
      static_cast<int>(std::lround(params_.correlation_sample_fraction * params_.num_particles));
  const double hx = box.width / 2, hy = box.height / 2;
  const double sigma = 0.1 * std::min(hx, hy);
  for (int i : pickDistinct(k)) {
    EllipseState& s = particles_[i];
    const double scale = 1.0 + rng_.gaussian(0.05);
    s.x = box.x + hx + rng_.gaussian(sigma);
    s.y = box.y + hy + rng_.gaussian(sigma);
    s.vx = v.x;
    s.vy = v.y;
    s.hx = hx * scale;
    s.hy = hy * scale;
    s.scale_rate = 0;
    constrain(s);
    fresh_[i] = kPinned;
  }
}

void ParticleFilter::propagate(EllipseState& s) {
  const double d = params_.velocity_damping;
  s.x += s.vx + rng_.gaussian(params_.noise_position_px);
  s.y += s.vy + rng_.gaussian(params_.noise_position_px);
  s.vx = d * s.vx + rng_.gaussian(params_.noise_velocity_px);
  s.vy = d * s.vy + rng_.gaussian(params_.noise_velocity_px);
  s.scale_rate = d * s.scale_rate + rng_.gaussian(params_.noise_scale_rate);
  const double f = 1.0 + s.scale_rate;
  s.hx = s.hx * f + rng_.gaussian(params_.noise_axes_px);
  s.hy = s.hy * f + rng_.gaussian(params_.noise_axes_px);
  constrain(s);
}

void ParticleFilter::constrain(EllipseState& s) {
  if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.hx) || !std::isfinite(s.hy) ||
      !std::isfinite(s.vx) || !std::isfinite(s.vy) || !std::isfinite(s.scale_rate)) {
    s = {size_.width / 2.0, size_.height / 2.0, 0, 0, 10, 12, 0};
  }
  const double w = size_.width - 1.0, h = size_.height - 1.0;
  if (s.x < 0 || s.x > w) {
    s.x = std::clamp(s.x, 0.0, w);
    s.vx = 0;
  }
  if (s.y < 0 || s.y > h) {
    s.y = std::clamp(s.y, 0.0, h);
    s.vy = 0;
  }
  // The image bounds the size first, then the enrolled size range does.
  const double max_axis =
      std::max(params_.min_axis_px,
               std::min(axis_hi_, params_.max_axis_fraction * std::min(size_.width, size_.height)));
  const double min_axis = std::clamp(axis_lo_, params_.min_axis_px, max_axis);
  s.hx = std::clamp(s.hx, min_axis, max_axis);
  s.hy = std::clamp(s.hy, min_axis, max_axis);
  if (s.hy > params_.max_aspect * s.hx) s.hy = params_.max_aspect * s.hx;
  if (s.hx > params_.max_aspect * s.hy) s.hx = params_.max_aspect * s.hy;
  s.scale_rate = std::clamp(s.scale_rate, -0.2, 0.2);
}

// ---- the frame's scores ----

// Colour bins once per frame, only where some sample looks (the whole frame while the
// background is being measured, which it is then).
void ParticleFilter::convertBins(const cv::Mat& bgr) {
  if (background_.calibrating()) {
    tiles_.convertAll(bgr, template_.enabled());
    background_.measure(tiles_.bins(), hist_, models_, sqrt_q_, init_positions_, searchAxes());
    return;
  }
  tiles_.begin(bgr, template_.enabled());
  const double k = std::max(1.0, background_.ringScale());
  for (const auto& s : particles_) tiles_.mark(s.ellipse(), k);
  tiles_.convertMarked(bgr);
}

// rho of every model at one ellipse (0 when too little of it is in the image).
void ParticleFilter::rhosAt(const Ellipse& e, std::vector<double>& rho) {
  modelRhos(hist_, tiles_.bins(), e, sqrt_q_, params_.min_visible_fraction, rho);
}

void ParticleFilter::cover(const Ellipse& e) {
  tiles_.cover(*frame_, e, std::max(1.0, background_.ringScale()));
}

const std::vector<double>& ParticleFilter::rhoAt(const Ellipse& e) {
  rhosAt(e, rho_models_);
  return rho_models_;
}

void ParticleFilter::measure() {
  const int n = params_.num_particles;
  const double inv2s2 = 1.0 / (2.0 * params_.weight_sigma * params_.weight_sigma);
  found_ = 0;
  double max_log = -std::numeric_limits<double>::infinity();
  // The ring terms also while the layout cue is locked: without them the samples shrink onto
  // the face, whose rho ranks the cameras worse (the editor's best view; docs/notes/tracking.md).
  const double ring = background_.ringScale();
  // The template cue only while tracking: searching, the template may be stale. Each view's
  // score gains lambda (ncc - 1) with that view's template; a view without one yet is judged
  // on colour alone (so a turned head is not held to the front template).
  if (template_.enabled()) template_.seed(models_);
  const double lambda =
      template_.anyTemplate() && status_ == TrackStatus::Tracking ? params_.template_weight : 0.0;
  const cv::Mat& bins = tiles_.bins();
  // Once E[S] has had no evidence past the timeout, what it holds is known not to be the
  // person: a sample without evidence then weighs evidence_timed_out_floor, so a person who
  // comes back (with evidence, if a little less like the model) takes the samples at once.
  const bool timed_out =
      params_.evidence_timeout_s > 0 && evidence_age_s_ > params_.evidence_timeout_s;
  const double floor =
      timed_out ? std::min(params_.evidence_weight_floor, params_.evidence_timed_out_floor)
                : params_.evidence_weight_floor;
  const bool use_evidence = motion_.available() && floor < 1.0;
  const bool detected = use_evidence && !detections_.found.empty();
  for (int i = 0; i < n; ++i) {
    const double visible = hist_.compute(bins, particles_[i].ellipse(), ring);
    double best = 0;
    bool meets = false;
    if (visible >= params_.min_visible_fraction) {
      best = -1.0;
      // The grey patch once per sample, compared with every view's template.
      const bool have_patch =
          lambda > 0 && template_.samplePatch(tiles_.grey(), particles_[i].ellipse());
      for (std::size_t m = 0; m < models_.size(); ++m) {
        const double rho = hist_.bhattacharyya(sqrt_q_[m]);
        double score = background_.sampleScore(hist_, m, rho, sqrt_q_[m]);
        if (have_patch && template_.hasTemplate(m)) score += lambda * (template_.patchNcc(m) - 1.0);
        best = std::max(best, score);
        meets = meets || rho > background_.threshold(m);
      }
    }
    found_ += meets ? 1 : 0;
    weights_[i] = -(1.0 - best) * inv2s2;  // log weight for now
    if (geometry_) weights_[i] += geometry_->logWeight(particles_[i].ellipse());
    if (use_evidence) {
      // A multiplicative factor in [floor, 1]: a sample on a static look-alike loses against
      // one on a person who moved, while among samples with evidence colour decides.
      double e = motion_.evidence(particles_[i].ellipse());
      if (detected) e = std::max(e, detectionEvidence(detections_, particles_[i].ellipse()));
      const double f = floor + (1.0 - floor) * std::min(1.0, e / params_.evidence_full_fraction);
      weights_[i] += std::log(std::max(f, 1e-12));
    }
    max_log = std::max(max_log, weights_[i]);
  }
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += (weights_[i] = std::exp(weights_[i] - max_log));
  for (int i = 0; i < n; ++i) weights_[i] /= sum;
}

void ParticleFilter::estimate() {
  double w = 0;
  estimate_ = weightedSum(false, w);  // the weights sum to 1
  have_estimate_ = true;
}

// The weighted mean of the samples the lock did not draw this frame (E[S] if it drew all).
Ellipse ParticleFilter::colourEstimate() const {
  double w = 0;
  const EllipseState s = weightedSum(true, w);
  if (!(w > 0)) return estimate_.ellipse();
  return {s.x / w, s.y / w, s.hx / w, s.hy / w};
}

// Sum of w_i s_i over the samples (without those the lock pinned, with skip_pinned); `w` gets
// the sum of their weights.
EllipseState ParticleFilter::weightedSum(bool skip_pinned, double& w) const {
  EllipseState e{};
  e.x = e.y = e.vx = e.vy = e.hx = e.hy = e.scale_rate = 0;
  w = 0;
  for (int i = 0; i < params_.num_particles; ++i) {
    if (skip_pinned && fresh_[i] == kPinned) continue;
    const double wi = weights_[i];
    const EllipseState& s = particles_[i];
    w += wi;
    e.x += wi * s.x;
    e.y += wi * s.y;
    e.vx += wi * s.vx;
    e.vy += wi * s.vy;
    e.hx += wi * s.hx;
    e.hy += wi * s.hy;
    e.scale_rate += wi * s.scale_rate;
  }
  return e;
}

void ParticleFilter::scoreEstimate(TrackResult& result, const Ellipse& at) {
  rhosAt(at, rho_models_);
  const double s = params_.similarity_smoothing;
  if (smoothed_.size() != models_.size())
    smoothed_ = rho_models_;
  else
    for (std::size_t m = 0; m < models_.size(); ++m)
      smoothed_[m] = s * smoothed_[m] + (1.0 - s) * rho_models_[m];
  result.scores.clear();
  int best = 0;
  for (std::size_t m = 0; m < models_.size(); ++m) {
    result.scores.push_back(
        {models_[m].view, rho_models_[m], smoothed_[m], background_.threshold(m)});
    if (smoothed_[m] > smoothed_[best]) best = static_cast<int>(m);
  }
  result.best_model = best;
  result.best_view = models_[best].view;
  result.threshold = background_.threshold(best);
}

// ---- motion evidence ----

// The frame's time (time_s, else one default period on), then the background model: it does
// not learn under the person the tracker holds with evidence, so one who stops keeps it.
void ParticleFilter::updateMotion(const cv::Mat& bgr, double time_s) {
  if (!std::isfinite(time_s)) time_s = have_time_ ? time_s_ + kDefaultFramePeriodS : 0.0;
  // A clock that jumps back, or far ahead (a paused file), is one frame period.
  dt_s_ = have_time_ ? time_s - time_s_ : 0.0;
  if (have_time_ && (dt_s_ < 0 || dt_s_ > 5.0)) dt_s_ = kDefaultFramePeriodS;
  time_s_ = time_s;
  have_time_ = true;
  collectDetections();
  if (!motion_.enabled()) return;
  std::optional<Ellipse> freeze;
  const bool with_evidence =
      params_.evidence_timeout_s <= 0 || evidence_age_s_ <= params_.evidence_timeout_s;
  if (status_ == TrackStatus::Tracking && have_estimate_ && with_evidence &&
      pending_init_ == Init::None)
    freeze = estimate_.ellipse();
  motion_.update(bgr, dt_s_, freeze);
}

// The evidence at E[S] and its age; a lock whose age passed evidence_timeout_s is timed out.
// With the geometry cue, an E[S] where no head can be (more than three softnesses from any
// such place: a ceiling patch, the image's edge, a blob of no head's size) has no evidence,
// whatever moves there and whether or not the motion cue is available.
// A person detector's fresh detections add evidence (a person who has never moved); their
// absence is judged only where the motion cue is available.
void ParticleFilter::scoreEvidence(TrackResult& result) {
  const bool impossible = geometry_ && geometry_->distanceM(estimate_.ellipse()) >
                                           3.0 * geometry_->geometry().softness_m;
  const Ellipse e = estimate_.ellipse();
  const double detector = detector_fresh_ ? detectionEvidence(detections_, e) : -1.0;
  result.detector_evidence = detector;
  const double motion = motion_.available() ? motion_.evidence(e) : -1.0;
  result.person_evidence = std::max(motion, detector);
  // The target left the image: E[S] mostly outside it (the lock let go there, or the colour
  // filter's estimate sits on the edge).
  const cv::Rect2d box(e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy);
  const double inside =
      box.area() > 0 ? (box & cv::Rect2d(0, 0, size_.width, size_.height)).area() / box.area()
                     : 0.0;
  // The samples' centres are kept inside the image, so a colour estimate whose centre lies on
  // the border (within 1 px) followed a target that went further.
  const bool on_border =
      e.x <= 1 || e.y <= 1 || e.x >= size_.width - 2.0 || e.y >= size_.height - 2.0;
  const bool leaving =
      params_.exit_visible_fraction > 0 && (inside < params_.exit_visible_fraction || on_border);
  // ... or it jumped away from a box that touched the border: the colour filter let a target
  // that walked out go for the best thing left in view.
  const bool jumped =
      have_last_box_ && last_inside_ < 0.999 &&
      std::hypot(e.x - last_box_.x, e.y - last_box_.y) > 2.0 * std::max(last_box_.hx, last_box_.hy);
  if ((leaving || (jumped && params_.exit_visible_fraction > 0)) &&
      status_ == TrackStatus::Tracking)
    exited_ = true;
  last_box_ = e;
  last_inside_ = inside;
  have_last_box_ = true;
  // Back: E[S] wholly in view (not the edge he left by, whose body box still has evidence)
  // with evidence; or, without either cue, nothing to judge with once it is inside.
  const bool back = inside >= 0.95 && !on_border;
  if (exited_ && back &&
      ((!motion_.available() && detector < 0) || motion >= params_.evidence_min_fraction ||
       detector > 0))
    exited_ = false;
  if (exited_) {
    // Whatever E[S] holds now (the edge, a look-alike the samples went to) is no lock until it
    // shows evidence: timed out at once, so the status is searching and the search spreads.
    evidence_age_s_ = std::max(evidence_age_s_ + dt_s_, params_.evidence_timeout_s + dt_s_);
  } else if (impossible) {
    evidence_age_s_ += dt_s_;
  } else if (!motion_.available()) {
    // Off, warming up or the camera moved: neither evidence nor its absence.
    evidence_age_s_ = 0;
  } else if (motion >= params_.evidence_min_fraction || detector > 0) {
    evidence_age_s_ = 0;
  } else {
    evidence_age_s_ += dt_s_;
  }
  result.evidence_age_s = evidence_age_s_;
  result.evidence_timed_out =
      (params_.evidence_timeout_s > 0 && evidence_age_s_ > params_.evidence_timeout_s) || exited_;
}

// The larger of the two cues at `e`, as scoreEvidence() combines them for E[S]; -1 when
// neither is available.
double ParticleFilter::personEvidenceAt(const Ellipse& e) const {
  const double motion = motion_.enabled() && motion_.available() ? motion_.evidence(e) : -1.0;
  const double detector = detector_fresh_ ? detectionEvidence(detections_, e) : -1.0;
  return std::max(motion, detector);
}

void ParticleFilter::setDetections(PersonDetections detections) {
  if (!std::isfinite(detections.time_s)) return;
  // Bounded: at most a few runs per second are fresh; older ones go in collectDetections().
  if (detector_runs_.size() >= 64) detector_runs_.erase(detector_runs_.begin());
  detector_runs_.push_back(std::move(detections));
}

void ParticleFilter::collectDetections() {
  detections_.found.clear();
  detector_fresh_ = false;
  const double hold = params_.detector_hold_s;
  std::erase_if(detector_runs_, [&](const PersonDetections& d) {
    return time_s_ - d.time_s > hold || d.time_s - time_s_ > hold;  // stale, or another clock
  });
  if (hold <= 0) return;
  for (const PersonDetections& d : detector_runs_) {
    if (d.frame_size != size_ || d.time_s > time_s_ + 1e-6) continue;
    detector_fresh_ = true;
    detections_.found.insert(detections_.found.end(), d.found.begin(), d.found.end());
  }
}

void ParticleFilter::updateStatus(TrackResult& result) {
  const int n = params_.num_particles;
  result.found_fraction = static_cast<double>(found_) / n;
  const bool found = found_ >= params_.kickoff_fraction * n || lock_.locked();
  if (found && result.evidence_timed_out) {
    // The colour says target, but nothing that moves is there (a chair, a dark patch, the
    // image's edge): not a lock. Let the layout cue go and search the image again.
    if (status_ == TrackStatus::Tracking) spread_next_ = true;
    if (lock_.locked()) lock_.forget(false);
    status_ = TrackStatus::Searching;
  } else if (found) {
    status_ = TrackStatus::Tracking;
    good_ = estimate_;
    have_good_ = true;
  } else if (status_ == TrackStatus::Tracking) {
    status_ = TrackStatus::Lost;
  }
}

void ParticleFilter::adapt(const TrackResult& result) {
  if (params_.adapt_alpha <= 0 || status_ != TrackStatus::Tracking) return;
  const int m = result.best_model;
  if (models_[m].view == "front" && !params_.adapt_front) return;
  if (result.scores[m].rho <= params_.adapt_min_rho) return;
  rhosAt(estimate_.ellipse(), rho_models_);  // leaves p(E[S]) in hist_
  if (hist_.empty()) return;
  hist_.normalized(p_scratch_);
  const double a = params_.adapt_alpha;
  std::vector<float>& q = models_[m].histogram;
  for (std::size_t u = 0; u < q.size(); ++u)
    q[u] = static_cast<float>((1.0 - a) * q[u] + a * p_scratch_[u]);
  sqrt_q_[m] = sqrtHistogram(q);
  background_.modelChanged(m, q);
}

// The clusters of samples, each scored against the best model.
void ParticleFilter::hypotheses(TrackResult& result) {
  clusterer_.cluster(particles_, weights_, params_.max_hypotheses, result.hypotheses);
  if (result.hypotheses.empty()) return;
  const auto& sq = sqrt_q_[result.best_model];
  for (Hypothesis& h : result.hypotheses) {
    const double visible = hist_.compute(tiles_.bins(), {h.x, h.y, h.hx, h.hy});
    h.rho = visible >= params_.min_visible_fraction ? hist_.bhattacharyya(sq) : 0.0;
  }
}

double ParticleFilter::bestRho() const {
  return *std::max_element(rho_models_.begin(), rho_models_.end());
}

// `colour` is the colour filter's estimate this frame (colourEstimate() while locked).
void ParticleFilter::learnCorrelation(const cv::Mat& bgr, TrackResult& result,
                                      const Ellipse& colour) {
  if (!lock_.enabled()) return;
  CorrelationLock::Frame f;
  f.index = frame_index_;
  f.rho = bestRho();
  f.colour_found = found_ >= params_.kickoff_fraction * params_.num_particles &&
                   f.rho > background_.threshold(result.best_model) && !result.evidence_timed_out;
  f.colour = colour;
  f.estimate = estimate_.ellipse();
  f.samples = &particles_;
  f.weights = &weights_;
  f.hypotheses = &result.hypotheses;
  f.mu = &background_.mu();
  f.thresholds = &background_.thresholds();
  const CorrelationLock::Outcome out = lock_.learn(bgr, f, *this);
  if (out.restarted) lock_.writeEstimate(estimate_);
  result.correlation_locked = out.locked;
  result.correlation_psr = out.psr;
}

}  // namespace roomcast::tracking

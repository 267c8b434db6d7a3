// ParticleFilter: the implementation behind Tracker::create(). See tracker.hpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "roomcast/tracking/correlation_filter.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

const char* toString(TrackStatus status) {
  switch (status) {
    case TrackStatus::Searching:
      return "searching";
    case TrackStatus::Tracking:
      return "tracking";
    case TrackStatus::Lost:
      return "lost";
  }
  return "searching";
}

namespace {

bool finite(double v) {
  return std::isfinite(v);
}

// Where the line a x + b y + c = 0 crosses the rectangle [0, w-1] x [0, h-1]; false when
// it misses it.
bool clipLine(double a, double b, double c, cv::Size size, cv::Point2d& p0, cv::Point2d& p1) {
  const double w = size.width - 1.0, h = size.height - 1.0;
  std::vector<cv::Point2d> pts;
  auto add = [&](double x, double y) {
    if (x >= -1e-9 && x <= w + 1e-9 && y >= -1e-9 && y <= h + 1e-9) pts.emplace_back(x, y);
  };
  if (std::abs(b) > 1e-12) {
    add(0, -c / b);
    add(w, -(a * w + c) / b);
  }
  if (std::abs(a) > 1e-12) {
    add(-c / a, 0);
    add(-(b * h + c) / a, h);
  }
  if (pts.empty()) return false;
  // The two points furthest apart (corners may appear twice).
  double best = -1;
  for (const auto& u : pts)
    for (const auto& v : pts) {
      const double d = (u.x - v.x) * (u.x - v.x) + (u.y - v.y) * (u.y - v.y);
      if (d > best) {
        best = d;
        p0 = u;
        p1 = v;
      }
    }
  return true;
}

}  // namespace

class ParticleFilter final : public Tracker {
 public:
  ParticleFilter(const Params& params, std::vector<TargetModel> models)
      : params_(params),
        rng_(params.seed),
        indexer_(params.layout),
        hist_(params.layout.size(), params.max_pixels_per_ellipse),
        cf_(correlationParams(params)) {
    installModels(std::move(models));
    particles_.resize(params_.num_particles);
    scratch_.resize(params_.num_particles);
    weights_.assign(params_.num_particles, 1.0 / params_.num_particles);
    rho_best_.assign(params_.num_particles, 0.0);
    fresh_.assign(params_.num_particles, 0);
    cumulative_.resize(params_.num_particles);
  }

  std::string setModels(std::vector<TargetModel> models) override {
    if (std::string err = checkModels(models, params_.layout); !err.empty()) return err;
    const bool same_views =
        models.size() == models_.size() &&
        std::equal(models.begin(), models.end(), models_.begin(),
                   [](const TargetModel& a, const TargetModel& b) { return a.view == b.view; });
    installModels(std::move(models));
    if (!same_views) {
      // Thresholds are per model: measure the background again on the next frame.
      resetBackground();
      smoothed_.clear();
      templates_.clear();  // per view
    }
    return "";
  }
  const std::vector<TargetModel>& models() const override { return models_; }
  const Params& params() const override { return params_; }

  void reset() override {
    pending_init_ = Init::WholeImage;
    init_positions_.clear();
    hint_.reset();
    status_ = TrackStatus::Searching;
    smoothed_.clear();
    have_good_ = false;
    proposal_ready_ = false;
    ring_base_pending_ = false;
    templates_.clear();
    take_template_from_init_ = false;
    unlockCorrelation();
    cf_lock_on_init_ = false;
    cf_ref_rho_ = 0;
    cf_last_box_ = {};
    cf_last_frame_ = 0;
    resetBackground();
    resetBackgroundHistogram();
  }

  bool initAround(const std::vector<Ellipse>& positions, double position_sigma_px) override {
    if (positions.empty() || !finite(position_sigma_px) || position_sigma_px < 0) return false;
    for (const auto& e : positions)
      if (!wellFormed(e, 0.5)) return false;
    reset();
    pending_init_ = Init::Around;
    ring_base_pending_ = true;
    take_template_from_init_ = true;
    cf_lock_on_init_ = positions.size() == 1;
    init_positions_ = positions;
    init_sigma_ = position_sigma_px;
    return true;
  }

  bool hintLine(double a, double b, double c, double sigma_px, double fraction,
                cv::Size2d axes) override {
    if (!finite(a) || !finite(b) || !finite(c) || !finite(sigma_px) || sigma_px < 0 ||
        !validFraction(fraction) || !validAxes(axes))
      return false;
    const double n = std::hypot(a, b);
    if (n < 1e-12) return false;
    Hint h;
    h.line = true;
    h.a = a / n;
    h.b = b / n;
    h.c = c / n;
    h.sigma = sigma_px;
    h.fraction = fraction;
    h.axes = axes;
    hint_ = h;
    return true;
  }

  bool hintPoint(cv::Point2d point, cv::Matx22d cov, double fraction, cv::Size2d axes) override {
    if (!finite(point.x) || !finite(point.y) || !validFraction(fraction) || !validAxes(axes))
      return false;
    for (int i = 0; i < 4; ++i)
      if (!finite(cov.val[i])) return false;
    const double xx = cov(0, 0), yy = cov(1, 1), xy = 0.5 * (cov(0, 1) + cov(1, 0));
    if (xx < 0 || yy < 0 || xx * yy - xy * xy < -1e-9 * std::max(1.0, xx * yy)) return false;
    // Cholesky factor of the (semi-definite) covariance: p + L z, z ~ N(0, I).
    Hint h;
    h.line = false;
    h.point = point;
    h.l11 = std::sqrt(xx);
    h.l21 = h.l11 > 1e-12 ? xy / h.l11 : 0.0;
    h.l22 = std::sqrt(std::max(0.0, yy - h.l21 * h.l21));
    h.fraction = fraction;
    h.axes = axes;
    hint_ = h;
    return true;
  }

  TrackResult update(const cv::Mat& frame) override {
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

    TrackResult result;
    result.frame_ok = true;
    const int n = params_.num_particles;
    std::fill(fresh_.begin(), fresh_.end(), 0);
    if (pending_init_ != Init::None) {
      if (pending_init_ == Init::WholeImage) buildProposal(*bgr);
      initialise();
    } else {
      resample();
      const double search = status_ == TrackStatus::Tracking ? params_.tracking_search_fraction
                                                             : params_.search_fraction;
      if (search > 0) {
        const int k = static_cast<int>(std::lround(search * n));
        // While tracking, the few look-elsewhere samples reuse the map for a few frames.
        if (k > 0 && (status_ != TrackStatus::Tracking || !proposal_ready_ ||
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
        if (result.hint_applied && cf_locked_ && hintMisses(cf_box_)) forgetCorrelation(false);
      }
      for (int i = 0; i < n; ++i)
        if (!fresh_[i]) propagate(particles_[i]);
      if (cf_locked_) followCorrelation(*bgr);
    }
    hint_.reset();

    // Colour bins once per frame, only where some sample looks (the whole frame while the
    // background is being measured).
    const bool calibrating = background_frames_done_ < params_.background_frames;
    if (calibrating) {
      indexer_.compute(*bgr, cv::Rect(0, 0, size_.width, size_.height), bins_);
      if (useTemplate()) cv::cvtColor(*bgr, gray_, cv::COLOR_BGR2GRAY);
      tiles_.assign(static_cast<std::size_t>((size_.width + kTile - 1) / kTile) *
                        ((size_.height + kTile - 1) / kTile),
                    2);  // every tile converted
      const bool first = background_frames_done_ == 0;
      measureBackground();
      measureRingBase();
      if (first) measureBackgroundWeights();
    } else {
      computeBins(*bgr);
    }

    measure();
    estimate();
    // rho, the best view and the smoothing are the colour filter's, at its own estimate (the
    // samples the lock drew at its box left out): the editor compares cameras by front rho
    // within a few hundredths, and the box, or an estimate pulled towards it, scores a head
    // that turned away otherwise than the colour filter does (see README).
    const Ellipse colour_estimate = cf_locked_ ? colourEstimate() : estimate_.ellipse();
    coverEllipse(*bgr, colour_estimate);  // E[S] may lie between clusters of samples
    scoreEstimate(result, colour_estimate);
    if (cf_locked_) takeCorrelationEstimate();
    updateStatus(result);
    adapt(result);
    updateTemplate(result);
    hypotheses(result);
    learnCorrelation(*bgr, result, colour_estimate);

    result.status = status_;
    result.estimate = estimate_;
    result.frame_index = frame_index_++;
    result.update_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    last_ = result;
    return result;
  }

  TrackStatus status() const override { return status_; }
  const std::vector<EllipseState>& particles() const override { return particles_; }
  const std::vector<double>& weights() const override { return weights_; }

 private:
  enum class Init { None, WholeImage, Around };
  struct Hint {
    bool line = true;
    double a = 0, b = 0, c = 0, sigma = 0;  // line
    cv::Point2d point;                      // point: point + L z
    double l11 = 0, l21 = 0, l22 = 0;
    double fraction = 0;
    cv::Size2d axes;
  };

  static bool validFraction(double f) { return finite(f) && f > 0 && f <= 1; }
  static bool validAxes(cv::Size2d a) {
    return finite(a.width) && finite(a.height) && a.width >= 0 && a.height >= 0;
  }

  void installModels(std::vector<TargetModel> models) {
    models_ = std::move(models);
    sqrt_q_.clear();
    for (const auto& m : models_) sqrt_q_.push_back(sqrtHistogram(m.histogram));
    rho_models_.assign(models_.size(), 0.0);
    box_rho_.assign(models_.size(), 0.0);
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
    const bool keep_weights = mu_.size() == models_.size() && !sqrt_bg_.empty();
    if (mu_.size() != models_.size()) resetBackground();
    resetBackgroundHistogram(keep_weights);
  }

  // The background histogram and CBWH weights are measured on the next calibrating frame,
  // unless `keep`: new models for the same background.
  void resetBackgroundHistogram(bool keep = false) {
    if (!keep) {
      sqrt_bg_.clear();
      bg_v_.assign(static_cast<std::size_t>(params_.layout.size()), 1.f);
      weighted_ = false;
    }
    wq_.assign(models_.size(), {});
    if (weighted_)
      for (std::size_t m = 0; m < models_.size(); ++m)
        wq_[m] = weightedSqrtHistogram(models_[m].histogram, bg_v_);
  }

  // The background histogram (for surround_background_weight) and the CBWH weights, from the
  // surround of the initAround() ellipse(s), or the whole frame.
  void measureBackgroundWeights() {
    if ((params_.background_weighting <= 0 && params_.surround_background_weight <= 0) ||
        models_.empty())
      return;
    const int nb = params_.layout.size();
    std::vector<float> o(static_cast<std::size_t>(nb), 0.f);
    if (!init_positions_.empty()) {
      for (const auto& e : init_positions_) {
        hist_.compute(bins_, e, std::max(1.05, params_.background_scale));
        hist_.ringNormalized(p_scratch_);
        for (int u = 0; u < nb; ++u) o[u] += p_scratch_[u];
      }
    } else {
      for (int r = 0; r < bins_.rows; r += 2) {
        const std::uint16_t* row = bins_.ptr<std::uint16_t>(r);
        for (int c = 0; c < bins_.cols; c += 2)
          if (row[c] < nb) o[row[c]] += 1.f;
      }
    }
    double total = 0;
    for (float x : o) total += x;
    if (total > 0) {
      for (auto& x : o) x = static_cast<float>(x / total);
      sqrt_bg_ = sqrtHistogram(o);
    }
    if (params_.background_weighting <= 0) return;
    bg_v_ = backgroundWeights(o, nb, params_.background_weighting);
    weighted_ = true;
    resetBackgroundHistogram(true);
  }

  // The rho a sample's weight uses for model m: background weighted when that is on, else
  // `plain`.
  double weightRho(std::size_t m, double plain) const {
    return weighted_ ? hist_.weightedBhattacharyya(wq_[m], bg_v_) : plain;
  }

  void resetBackground() {
    background_frames_done_ = 0;
    bg_rho_.assign(models_.size(), {});
    mu_.assign(models_.size(), 0.0);
    sd_.assign(models_.size(), 0.0);
    threshold_.assign(models_.size(), 0.0);
    ring_base_.assign(models_.size(), 0.0);
  }

  TrackResult unusable(const char* why) {
    TrackResult r = last_;
    r.frame_ok = false;
    r.error = why;
    r.hint_applied = false;
    r.update_ms = 0;
    return r;
  }

  // The head size to search with: the last confident estimate's, else the models'.
  cv::Size2d searchAxes() const {
    if (have_good_) return {good_.hx, good_.hy};
    return enrolledAxes();
  }
  // The models' mean enrolled half axes (a guess from the image size without them).
  cv::Size2d enrolledAxes() const {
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

  void drawUniform(EllipseState& s) {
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

  // Colour proposal: the frame on a grid of proposal_step_px cells, each cell's bin given the
  // weight min(1, q_u / h_u) (Swain & Ballard's ratio histogram: colours frequent in a model
  // and rare in this frame), best over the models, averaged over a head-sized window and
  // squared, so the search samples are drawn where a head of the target's colours could be.
  void buildProposal(const cv::Mat& bgr) {
    proposal_ready_ = false;
    if (params_.search_proposal_fraction <= 0 || models_.empty()) return;
    const int d = std::max(1, params_.proposal_step_px);
    const cv::Size cells(size_.width / d, size_.height / d);
    if (cells.width < 1 || cells.height < 1) return;
    cv::resize(bgr, small_, cells, 0, 0, cv::INTER_NEAREST);
    indexer_.compute(small_, small_bins_);
    const int nb = params_.layout.size();
    image_hist_.assign(nb, 0.f);
    const int total = cells.area();
    for (int r = 0; r < cells.height; ++r) {
      const std::uint16_t* row = small_bins_.ptr<std::uint16_t>(r);
      for (int c = 0; c < cells.width; ++c) image_hist_[row[c]] += 1.f;
    }
    ratio_.assign(nb, 0.f);
    for (int u = 0; u < nb; ++u) {
      if (image_hist_[u] <= 0.f) continue;
      const float h = image_hist_[u] / static_cast<float>(total);
      float best = 0.f;
      for (const auto& m : models_) best = std::max(best, m.histogram[u] / h);
      ratio_[u] = std::min(1.f, best);
    }
    proposal_map_.create(cells, CV_32FC1);
    for (int r = 0; r < cells.height; ++r) {
      const std::uint16_t* row = small_bins_.ptr<std::uint16_t>(r);
      float* out = proposal_map_.ptr<float>(r);
      for (int c = 0; c < cells.width; ++c) out[c] = ratio_[row[c]];
    }
    const cv::Size2d axes = searchAxes();
    const int kx = std::max(1, static_cast<int>(std::lround(axes.width / d))) * 2 + 1;
    const int ky = std::max(1, static_cast<int>(std::lround(axes.height / d))) * 2 + 1;
    // Head-sized blobs, not large areas of a similar colour (a wooden floor): the mean over
    // the head window minus the mean over a window three times as large.
    cv::boxFilter(proposal_map_, proposal_surround_, CV_32F, cv::Size(3 * kx, 3 * ky),
                  cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
    cv::boxFilter(proposal_map_, proposal_map_, CV_32F, cv::Size(kx, ky), cv::Point(-1, -1), true,
                  cv::BORDER_REPLICATE);
    proposal_map_ -= proposal_surround_;
    proposal_cdf_.resize(static_cast<std::size_t>(total));
    double acc = 0;
    for (int r = 0, k = 0; r < cells.height; ++r) {
      const float* row = proposal_map_.ptr<float>(r);
      for (int c = 0; c < cells.width; ++c, ++k) {
        const double v = std::max(0.f, row[c]);
        acc += v * v;
        proposal_cdf_[k] = acc;
      }
    }
    proposal_cells_ = cells;
    proposal_ready_ = acc > 0;
  }

  // A search sample: from the colour proposal (search_proposal_fraction of the time), else
  // uniform over the image; sizes around searchAxes() either way.
  void drawSearch(EllipseState& s) {
    drawUniform(s);
    if (have_good_ && rng_.uniform(0.0, 1.0) < 0.5) {
      // Half of them with the enrolled size: the last estimate's size may be a look-alike's
      // (a smaller head further away), and a target-sized ellipse is what outscores it. Their
      // scale spans the whole range the size may take ([1/k, k], k = scale_range): a head
      // that comes back nearer the camera than where it was enrolled is 1.5x that size, and
      // with 0.7-1.6 almost no search sample fitted it while the filter held a look-alike
      // (classroom seed 2, cam2: not reacquired in the 18 frames left; see README).
      const cv::Size2d axes = enrolledAxes();
      const double k = params_.scale_range >= 1.0 ? params_.scale_range : 0.0;
      const double lo = k > 0 ? 1.0 / k : 0.7, hi = k > 0 ? k : 1.6;
      const double scale = std::exp(rng_.uniform(std::log(lo), std::log(hi)));
      s.hx = axes.width * scale;
      s.hy = axes.height * scale;
    }
    if (!proposal_ready_ || rng_.uniform(0.0, 1.0) >= params_.search_proposal_fraction) return;
    const double u = rng_.uniform(0.0, proposal_cdf_.back());
    const auto it = std::upper_bound(proposal_cdf_.begin(), proposal_cdf_.end(), u);
    const int k = static_cast<int>(std::min<std::ptrdiff_t>(
        it - proposal_cdf_.begin(), static_cast<std::ptrdiff_t>(proposal_cdf_.size()) - 1));
    const int d = std::max(1, params_.proposal_step_px);
    s.x = (k % proposal_cells_.width + rng_.uniform(0.0, 1.0)) * d;
    s.y = (k / proposal_cells_.width + rng_.uniform(0.0, 1.0)) * d;
    constrain(s);
  }

  void initialise() {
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
  const std::vector<int>& pickDistinct(int k) {
    const int n = params_.num_particles;
    k = std::clamp(k, 0, n);
    pick_.resize(n);
    std::iota(pick_.begin(), pick_.end(), 0);
    for (int j = 0; j < k; ++j) std::swap(pick_[j], pick_[rng_.uniform(j, n)]);
    pick_.resize(k);
    return pick_;
  }

  // Systematic resampling: one uniform draw, N evenly spaced pointers into the CDF.
  void resample() {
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

  bool applyHint() {
    const Hint& h = *hint_;
    cv::Point2d p0, p1;
    if (h.line && !clipLine(h.a, h.b, h.c, size_, p0, p1)) return false;  // misses the image
    cv::Size2d axes = h.axes;
    if (axes.width <= 0 || axes.height <= 0) {
      axes = have_estimate_ && wellFormed(estimate_.ellipse(), params_.min_axis_px)
                 ? cv::Size2d(estimate_.hx, estimate_.hy)
                 : searchAxes();
    }
    const int n = params_.num_particles;
    const int k = std::max(1, static_cast<int>(std::lround(h.fraction * n)));
    for (int i : pickDistinct(k)) {
      EllipseState& s = particles_[i];
      if (h.line) {
        const double t = rng_.uniform(0.0, 1.0), d = rng_.gaussian(h.sigma);
        s.x = p0.x + t * (p1.x - p0.x) + d * h.a;
        s.y = p0.y + t * (p1.y - p0.y) + d * h.b;
      } else {
        const double z1 = rng_.gaussian(1.0), z2 = rng_.gaussian(1.0);
        s.x = h.point.x + h.l11 * z1;
        s.y = h.point.y + h.l21 * z1 + h.l22 * z2;
      }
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

  // Whether `box` lies well off the hint: its centre more than 3 sigma plus half its diagonal
  // from the line, or from the point (sigma: the covariance's larger axis).
  bool hintMisses(const cv::Rect2d& box) const {
    const Hint& h = *hint_;
    const double cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    const double half = std::hypot(box.width, box.height) / 2;
    if (h.line) return std::abs(h.a * cx + h.b * cy + h.c) > 3 * h.sigma + half;
    const double xx = h.l11 * h.l11, yy = h.l21 * h.l21 + h.l22 * h.l22, xy = h.l11 * h.l21;
    const double big = 0.5 * (xx + yy) + std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
    return std::hypot(cx - h.point.x, cy - h.point.y) > 3 * std::sqrt(big) + half;
  }

  void propagate(EllipseState& s) {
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

  void constrain(EllipseState& s) {
    if (!finite(s.x) || !finite(s.y) || !finite(s.hx) || !finite(s.hy) || !finite(s.vx) ||
        !finite(s.vy) || !finite(s.scale_rate)) {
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
    const double max_axis = std::max(
        params_.min_axis_px,
        std::min(axis_hi_, params_.max_axis_fraction * std::min(size_.width, size_.height)));
    const double min_axis = std::clamp(axis_lo_, params_.min_axis_px, max_axis);
    s.hx = std::clamp(s.hx, min_axis, max_axis);
    s.hy = std::clamp(s.hy, min_axis, max_axis);
    if (s.hy > params_.max_aspect * s.hx) s.hy = params_.max_aspect * s.hx;
    if (s.hx > params_.max_aspect * s.hy) s.hx = params_.max_aspect * s.hy;
    s.scale_rate = std::clamp(s.scale_rate, -0.2, 0.2);
  }

  double ringScale() const {
    return params_.surround_weight > 0 || params_.surround_background_weight > 0
               ? params_.surround_scale
               : 0.0;
  }

  // Bins only where some sample looks: the frame is cut into kTile x kTile tiles, every
  // tile a sample's (ring) box touches is marked, and each run of marked tiles in a tile
  // row is converted once. Cost follows the area the samples cover, not the frame size.
  static constexpr int kTile = 16;
  static constexpr int kProposalEveryTracking = 3;  // frames
  void computeBins(const cv::Mat& bgr) {
    bins_.create(bgr.size(), CV_16UC1);
    if (useTemplate()) gray_.create(bgr.size(), CV_8UC1);
    const int tw = (size_.width + kTile - 1) / kTile, th = (size_.height + kTile - 1) / kTile;
    tiles_.assign(static_cast<std::size_t>(tw) * th, 0);
    const double k = std::max(1.0, ringScale());
    for (const auto& s : particles_) markTiles(s.ellipse(), k, 1);
    convertMarked(bgr);
  }

  // Marks (as `value`) every tile the box x +- k hx, y +- k hy touches that is not converted.
  void markTiles(const Ellipse& e, double k, char value) {
    const int tw = (size_.width + kTile - 1) / kTile;
    const int x0 = std::clamp(static_cast<int>(std::floor(e.x - k * e.hx)), 0, size_.width - 1);
    const int x1 = std::clamp(static_cast<int>(std::ceil(e.x + k * e.hx)), 0, size_.width - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(e.y - k * e.hy)), 0, size_.height - 1);
    const int y1 = std::clamp(static_cast<int>(std::ceil(e.y + k * e.hy)), 0, size_.height - 1);
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
      for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
        char& t = tiles_[ty * tw + tx];
        if (t == 0) t = value;
      }
  }

  // Converts each run of tiles marked 1 in a tile row once (bins, and grey for the
  // template), then marks them 2 (done).
  void convertMarked(const cv::Mat& bgr) {
    const int tw = (size_.width + kTile - 1) / kTile, th = (size_.height + kTile - 1) / kTile;
    const bool grey = useTemplate();
    for (int ty = 0; ty < th; ++ty)
      for (int tx = 0; tx < tw;) {
        if (tiles_[ty * tw + tx] != 1) {
          ++tx;
          continue;
        }
        int end = tx;
        while (end < tw && tiles_[ty * tw + end] == 1) tiles_[ty * tw + end++] = 2;
        const cv::Rect roi =
            cv::Rect(tx * kTile, ty * kTile, (end - tx) * kTile, kTile) & cv::Rect({}, size_);
        indexer_.compute(bgr, roi, bins_);
        if (grey) {
          cv::Mat out = gray_(roi);
          cv::cvtColor(bgr(roi), out, cv::COLOR_BGR2GRAY);
        }
        tx = end;
      }
  }

  // The tiles under `e` (and its ring) that no sample touched: converted now, so that E[S],
  // which may lie between two clusters of samples, is not scored on last frame's bins.
  void coverEllipse(const cv::Mat& bgr, const Ellipse& e) {
    if (tiles_.empty() || !wellFormed(e, 0.5)) return;
    markTiles(e, std::max(1.0, ringScale()), 1);
    convertMarked(bgr);
  }

  bool useTemplate() const { return params_.template_weight > 0; }
  // The two layout cues exclude each other: a lock learnt at run time would hold a look-alike
  // against the template cue's enrolled layout (it moves the samples only a few at a time).
  bool useCorrelation() const { return params_.correlation_learning_rate > 0 && !useTemplate(); }

  // NCC of the patch at `e` (greyTemplate, target_model.hpp) with `t`, [-1, 1]; 0 for a flat
  // patch.
  double templateNcc(const Ellipse& e, const std::vector<float>& t) {
    if (!greyTemplate(gray_, e, patch_.data())) return 0.0;
    return patchNcc(t);
  }
  // NCC of the patch last written to patch_ with `t`.
  double patchNcc(const std::vector<float>& t) const {
    float d = 0.f;
    for (int i = 0; i < kTemplateSize; ++i) d += patch_[i] * t[i];
    return d;
  }

  // One template per model (view): a turned head is another view, and the front template
  // would pull the ellipse onto whatever still looks like a face (the neck). The template of
  // the best model is taken the first time that model is best while tracking (from the
  // initAround() ellipse on the frame it starts on, else from E[S], which the colour alone
  // placed: that view has no template yet), then adapted slowly while it is best and matches.
  // The next frame's samples use the template of this frame's best model.
  void updateTemplate(TrackResult& result) {
    if (!useTemplate() || result.best_model < 0) return;
    const int m = result.best_model;
    seedTemplates();
    std::vector<float>& t = templates_[m];
    const bool from_init = take_template_from_init_ && !init_positions_.empty();
    take_template_from_init_ = false;
    if (t.empty()) {
      if (status_ != TrackStatus::Tracking && !from_init) return;
      t.resize(kTemplateSize);
      if (!greyTemplate(gray_, from_init ? init_positions_[0] : estimate_.ellipse(), t.data())) {
        t.clear();
        return;
      }
      result.template_ncc = 1.0;
      return;
    }
    const double ncc = templateNcc(estimate_.ellipse(), t);
    result.template_ncc = ncc;
    const double a = params_.template_adapt_alpha;
    if (a <= 0 || status_ != TrackStatus::Tracking || ncc <= params_.template_adapt_min_ncc) return;
    // patch_ holds p(E[S]), unit norm: blend and normalise again.
    for (int i = 0; i < kTemplateSize; ++i)
      t[i] = static_cast<float>((1.0 - a) * t[i] + a * patch_[i]);
    normalizeTemplate(t.data(), kTemplateSize, 0.f);
  }

  // templates_ has one entry per model; an empty one starts from the model's enrolled
  // template (template_use_enrolled), else stays empty until taken at run time.
  void seedTemplates() {
    patch_.resize(kTemplateSize);
    if (templates_.size() == models_.size()) return;
    templates_.assign(models_.size(), {});
    if (!params_.template_use_enrolled) return;
    for (std::size_t m = 0; m < models_.size(); ++m)
      if (static_cast<int>(models_[m].grey_template.size()) == kTemplateSize)
        templates_[m] = models_[m].grey_template;
  }

  // rho of every model at one ellipse (0 when too little of it is in the image).
  void rhoAt(const Ellipse& e, std::vector<double>& rho) {
    const double visible = hist_.compute(bins_, e);
    for (std::size_t m = 0; m < models_.size(); ++m)
      rho[m] = visible >= params_.min_visible_fraction ? hist_.bhattacharyya(sqrt_q_[m]) : 0.0;
  }

  // mu and sigma of rho over a grid of background ellipses, away from known positions. The
  // threshold is mu + k sigma (the paper), but at least appearance_min_rho: mu + 2 sigma
  // is a 95 % test for a sample at a random place, and a searching filter does not stay
  // at random places, it settles on the background patch most like the target.
  void measureBackground() {
    const cv::Size2d axes = init_positions_.empty()
                                ? searchAxes()
                                : cv::Size2d(init_positions_[0].hx, init_positions_[0].hy);
    const double step = std::max(2.0, 0.75 * std::min(axes.width, axes.height));
    std::vector<double> rho(models_.size());
    bg_rho_.resize(models_.size());
    for (double y = axes.height; y + axes.height <= size_.height; y += step)
      for (double x = axes.width; x + axes.width <= size_.width; x += step) {
        bool near = false;
        for (const auto& e : init_positions_)
          near = near || (std::abs(x - e.x) < 2 * e.hx && std::abs(y - e.y) < 2 * e.hy);
        if (near) continue;
        rhoAt({x, y, axes.width, axes.height}, rho);
        for (std::size_t m = 0; m < models_.size(); ++m) bg_rho_[m].push_back(rho[m]);
      }
    ++background_frames_done_;
    for (std::size_t m = 0; m < models_.size(); ++m) {
      const auto& v = bg_rho_[m];
      if (v.empty()) continue;  // image too small for one background ellipse
      const double mu = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
      double sum2 = 0;
      for (double r : v) sum2 += (r - mu) * (r - mu);
      mu_[m] = mu;
      sd_[m] = std::sqrt(sum2 / v.size());
      threshold_[m] =
          std::max(params_.appearance_min_rho, mu_[m] + params_.appearance_k_sigma * sd_[m]);
    }
  }

  // The ring of a known target (initAround) holds some target colour of its own (long hair
  // below a face, the corners of a walking body): the surround term charges only ring rho
  // above that level, per model the highest over the given ellipses. 0 without initAround.
  void measureRingBase() {
    if (!ring_base_pending_) return;  // only on the frame initAround() starts on
    ring_base_pending_ = false;
    ring_base_.assign(models_.size(), 0.0);
    if (init_positions_.empty() || ringScale() <= 0) return;
    for (const auto& e : init_positions_) {
      if (hist_.compute(bins_, e, ringScale()) < params_.min_visible_fraction) continue;
      for (std::size_t m = 0; m < models_.size(); ++m)
        ring_base_[m] = std::max(ring_base_[m], hist_.ringBhattacharyya(sqrt_q_[m]));
    }
  }

  void measure() {
    const int n = params_.num_particles;
    const double inv2s2 = 1.0 / (2.0 * params_.weight_sigma * params_.weight_sigma);
    found_ = 0;
    double max_log = -std::numeric_limits<double>::infinity();
    // The ring terms also while the layout cue is locked: without them the samples shrink
    // onto the face, whose rho ranks the cameras worse (the editor's best view; see README).
    const double ring = ringScale();
    const double gamma = params_.surround_weight;
    const double gamma_bg = sqrt_bg_.empty() ? 0.0 : params_.surround_background_weight;
    // The template cue only while tracking: searching, the template may be stale.
    // Each view's score gains lambda (ncc - 1) with that view's template; a view without one
    // yet is judged on colour alone (so a turned head is not held to the front template).
    if (useTemplate()) seedTemplates();
    bool any_template = false;
    for (const auto& t : templates_) any_template = any_template || !t.empty();
    const double lambda =
        any_template && status_ == TrackStatus::Tracking ? params_.template_weight : 0.0;
    for (int i = 0; i < n; ++i) {
      const double visible = hist_.compute(bins_, particles_[i].ellipse(), ring);
      double best = 0;
      bool meets = false;
      if (visible >= params_.min_visible_fraction) {
        best = -1.0;
        // The grey patch once per sample, compared with every view's template.
        const bool have_patch =
            lambda > 0 && greyTemplate(gray_, particles_[i].ellipse(), patch_.data());
        for (std::size_t m = 0; m < models_.size(); ++m) {
          const double rho = hist_.bhattacharyya(sqrt_q_[m]);
          // The ring's rho squared: a ring that looks like the target (an ellipse shrunk
          // inside the head) costs nearly w, while the ring of a well-fitted head, which
          // always holds some neck, ear or hair (rho ~0.3), costs ~0.05 instead of ~0.15,
          // which used to let a look-alike with a plain-wall surround outscore the target.
          // Only the part above the known target's own ring costs (measureRingBase).
          const double ring_rho = ring > 0 ? hist_.ringBhattacharyya(sqrt_q_[m]) : 0.0;
          const double base = ring_base_[m];
          double score =
              weightRho(m, rho) - gamma * std::max(0.0, ring_rho * ring_rho - base * base);
          if (gamma_bg > 0 && ring > 0)
            score -= gamma_bg * std::max(0.0, ring_rho - hist_.ringBhattacharyya(sqrt_bg_));
          if (have_patch && !templates_[m].empty())
            score += lambda * (patchNcc(templates_[m]) - 1.0);
          best = std::max(best, score);
          meets = meets || rho > threshold_[m];
        }
      }
      found_ += meets ? 1 : 0;
      rho_best_[i] = best;
      weights_[i] = -(1.0 - best) * inv2s2;  // log weight for now
      max_log = std::max(max_log, weights_[i]);
    }
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += (weights_[i] = std::exp(weights_[i] - max_log));
    for (int i = 0; i < n; ++i) weights_[i] /= sum;
  }

  void estimate() {
    double w = 0;
    estimate_ = weightedSum(false, w);  // the weights sum to 1
    have_estimate_ = true;
  }

  // The weighted mean of the samples the lock did not draw this frame (E[S] if it drew all).
  Ellipse colourEstimate() const {
    double w = 0;
    const EllipseState s = weightedSum(true, w);
    if (!(w > 0)) return estimate_.ellipse();
    return {s.x / w, s.y / w, s.hx / w, s.hy / w};
  }

  // Sum of w_i s_i over the samples (without those the lock pinned, with skip_pinned);
  // `w` gets the sum of their weights.
  EllipseState weightedSum(bool skip_pinned, double& w) const {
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

  void scoreEstimate(TrackResult& result, const Ellipse& at) {
    rhoAt(at, rho_models_);
    const double s = params_.similarity_smoothing;
    if (smoothed_.size() != models_.size())
      smoothed_ = rho_models_;
    else
      for (std::size_t m = 0; m < models_.size(); ++m)
        smoothed_[m] = s * smoothed_[m] + (1.0 - s) * rho_models_[m];
    result.scores.clear();
    int best = 0;
    for (std::size_t m = 0; m < models_.size(); ++m) {
      result.scores.push_back({models_[m].view, rho_models_[m], smoothed_[m], threshold_[m]});
      if (smoothed_[m] > smoothed_[best]) best = static_cast<int>(m);
    }
    result.best_model = best;
    result.best_view = models_[best].view;
    result.threshold = threshold_[best];
  }

  void updateStatus(TrackResult& result) {
    const int n = params_.num_particles;
    result.found_fraction = static_cast<double>(found_) / n;
    const bool found = found_ >= params_.kickoff_fraction * n || cf_locked_;
    if (found) {
      status_ = TrackStatus::Tracking;
      good_ = estimate_;
      have_good_ = true;
    } else if (status_ == TrackStatus::Tracking) {
      status_ = TrackStatus::Lost;
    }
  }

  void adapt(const TrackResult& result) {
    if (params_.adapt_alpha <= 0 || status_ != TrackStatus::Tracking) return;
    const int m = result.best_model;
    if (models_[m].view == "front" && !params_.adapt_front) return;
    if (result.scores[m].rho <= params_.adapt_min_rho) return;
    rhoAt(estimate_.ellipse(), rho_models_);  // leaves p(E[S]) in hist_
    if (hist_.empty()) return;
    hist_.normalized(p_scratch_);
    const double a = params_.adapt_alpha;
    std::vector<float>& q = models_[m].histogram;
    for (std::size_t u = 0; u < q.size(); ++u)
      q[u] = static_cast<float>((1.0 - a) * q[u] + a * p_scratch_[u]);
    sqrt_q_[m] = sqrtHistogram(q);
    if (weighted_) wq_[m] = weightedSqrtHistogram(q, bg_v_);
  }

  // ---- the layout cue (correlation_filter.hpp) ----
  static CorrelationFilter::Params correlationParams(const Params& p) {
    CorrelationFilter::Params c;
    c.learning_rate = p.correlation_learning_rate;
    return c;
  }
  void unlockCorrelation() {
    cf_locked_ = false;
    cf_support_ = 0;
    cf_takeover_ = 0;
    cf_.clear();
  }
  // Lets go and forgets where the lock held (the relock may be anywhere), and with
  // `reference` also the first lock's rho (it was taken on a look-alike).
  void forgetCorrelation(bool reference) {
    unlockCorrelation();
    cf_last_box_ = {};
    if (reference) cf_ref_rho_ = 0;
  }
  // While locked: the filter finds the target around its last box; a fraction of the samples
  // is drawn there, so the colour filter stays with the target and takes over where it is
  // left when the lock is lost (psr below correlation_min_psr: the target is hidden or has
  // changed faster than the filter learns).
  void followCorrelation(const cv::Mat& bgr) {
    // The three scales every correlation_scale_every frames (the size changes slowly).
    cf_det_ = cf_.detect(bgr, cf_box_, frame_index_ % params_.correlation_scale_every == 0);
    if (!cf_det_.ok || cf_det_.psr < params_.correlation_min_psr) {
      unlockCorrelation();
      return;
    }
    cf_velocity_ = {cf_det_.box.x + cf_det_.box.width / 2 - (cf_box_.x + cf_box_.width / 2),
                    cf_det_.box.y + cf_det_.box.height / 2 - (cf_box_.y + cf_box_.height / 2)};
    cf_box_ = cf_det_.box;
    const int k =
        static_cast<int>(std::lround(params_.correlation_sample_fraction * params_.num_particles));
    const double hx = cf_box_.width / 2, hy = cf_box_.height / 2;
    const double sigma = 0.1 * std::min(hx, hy);
    for (int i : pickDistinct(k)) {
      EllipseState& s = particles_[i];
      const double scale = 1.0 + rng_.gaussian(0.05);
      s.x = cf_box_.x + hx + rng_.gaussian(sigma);
      s.y = cf_box_.y + hy + rng_.gaussian(sigma);
      s.vx = cf_velocity_.x;
      s.vy = cf_velocity_.y;
      s.hx = hx * scale;
      s.hy = hy * scale;
      s.scale_rate = 0;
      constrain(s);
      fresh_[i] = kPinned;
    }
  }
  // While locked, E[S] is the filter's box: colour alone shrinks the ellipse onto the face
  // and leaves a head that turned away for a skin-coloured patch.
  void takeCorrelationEstimate() {
    estimate_.x = cf_box_.x + cf_box_.width / 2;
    estimate_.y = cf_box_.y + cf_box_.height / 2;
    estimate_.hx = cf_box_.width / 2;
    estimate_.hy = cf_box_.height / 2;
    estimate_.vx = cf_velocity_.x;
    estimate_.vy = cf_velocity_.y;
    estimate_.scale_rate = cf_det_.scale - 1.0;
  }
  double bestRho() const { return *std::max_element(rho_models_.begin(), rho_models_.end()); }
  // The lock: learns the target while locked and the match is clear, and lets go of a box
  // that no longer looks like the target. It locks at once on an initAround() ellipse, else
  // where the colour filter has tracked for correlation_lock_frames frames in a row with rho
  // within correlation_rho_margin of the target's rho at the first lock and within reach of
  // where the lock last held it (a look-alike the colour filter settled on while the target
  // was hidden should not get it: the lock would keep it when the target comes back). And while
  // locked, a cluster of samples elsewhere that looks that much like the target and holds
  // correlation_takeover_margin more of the samples' weight than the locked box (the colour
  // filter's own judgement, surround terms included), for as many frames in a row, takes the
  // lock: the target came back while the filter held a look-alike. The reference rho stops
  // a head that turned away (rho 0.2-0.3 on OTB Girl) from losing its lock to a patch of the
  // face's colour (0.78) that colour alone prefers.
  // `colour` is the colour filter's estimate this frame (colourEstimate() while locked).
  void learnCorrelation(const cv::Mat& bgr, TrackResult& result, const Ellipse& colour) {
    if (!useCorrelation()) return;
    const double rho = bestRho();
    const double ref = cf_ref_rho_ - params_.correlation_rho_margin;
    const Hypothesis* takeover = nullptr;
    if (cf_locked_ && params_.correlation_takeover_margin > 0) {
      const double cx = cf_box_.x + cf_box_.width / 2, cy = cf_box_.y + cf_box_.height / 2;
      const double near = std::max(cf_box_.width, cf_box_.height) / 2;
      double here = 0;
      for (int i = 0; i < params_.num_particles; ++i)
        if (std::hypot(particles_[i].x - cx, particles_[i].y - cy) <= near) here += weights_[i];
      const Hypothesis* better = nullptr;
      bool clearly = false;
      for (const Hypothesis& h : result.hypotheses)
        if (std::hypot(h.x - cx, h.y - cy) > near && h.rho >= ref &&
            h.weight >= here + params_.correlation_takeover_margin) {
          better = &h;
          // Looks more like the target than the box at the first lock did: that lock was on a
          // look-alike, and so was its reference.
          clearly = h.rho >= cf_ref_rho_ + params_.correlation_rho_margin;
          break;
        }
      if (clearly) {
        // Let go and forget it: the colour filter goes to the target at once, and the lock
        // follows where it has settled (and with the size the ring terms give).
        forgetCorrelation(true);
        return;
      }
      cf_takeover_ = better ? cf_takeover_ + 1 : 0;
      if (cf_takeover_ >= params_.correlation_lock_frames) takeover = better;
    }
    if (cf_locked_ && !takeover) {
      // A box that looks less like every model than the background does on average is not
      // the target (an occluder the filter has started to learn): let go, do not learn it.
      coverEllipse(bgr, estimate_.ellipse());
      rhoAt(estimate_.ellipse(), box_rho_);
      bool like_target = false;
      for (std::size_t m = 0; m < models_.size(); ++m)
        if (box_rho_[m] >= mu_[m]) like_target = true;
      if (!like_target) {
        unlockCorrelation();
        return;
      }
      const double psr = cf_det_.psr;
      if (resizeYoungLock(bgr, colour)) {
        result.correlation_locked = cf_locked_;
        result.correlation_psr = cf_locked_ ? psr : 0;
        return;
      }
      cf_last_box_ = cf_box_;
      cf_last_frame_ = frame_index_;
      if (cf_det_.psr >= params_.correlation_learn_psr &&
          frame_index_ % params_.correlation_learn_every == 0)
        cf_.update(bgr, cf_det_);  // cf_box_ is its box
      result.correlation_psr = cf_det_.psr;
      result.correlation_locked = true;
      return;
    }
    const bool from_init = cf_lock_on_init_;
    cf_lock_on_init_ = false;
    Ellipse at = estimate_.ellipse();
    if (from_init) {
      // Only on an ellipse that meets the appearance condition: a start on the background
      // would be held and reported as tracking.
      at = init_positions_[0];
      rhoAt(at, rho_models_);
      bool looks = false;
      for (std::size_t m = 0; m < models_.size(); ++m)
        looks = looks || rho_models_[m] > threshold_[m];
      if (!looks) return;
    } else if (takeover) {
      // At the cluster's size (the lock's shape is applied below): the lock may have held a
      // look-alike or an occluder of another size while the target was away.
      at = {takeover->x, takeover->y, takeover->hx, takeover->hy};
    } else {
      // Where the target can have gone since the lock last held it, at most
      // correlation_reach_rate box widths per frame.
      const double reach =
          std::hypot(cf_last_box_.width, cf_last_box_.height) +
          params_.correlation_reach_rate * cf_last_box_.width * (frame_index_ - cf_last_frame_);
      const bool reachable = params_.correlation_reach_rate <= 0 || cf_last_box_.area() <= 0 ||
                             std::hypot(at.x - (cf_last_box_.x + cf_last_box_.width / 2),
                                        at.y - (cf_last_box_.y + cf_last_box_.height / 2)) <= reach;
      const bool colour_found = found_ >= params_.kickoff_fraction * params_.num_particles &&
                                rho > threshold_[result.best_model] &&
                                (cf_ref_rho_ <= 0 || rho >= ref) && reachable;
      cf_support_ = colour_found ? cf_support_ + 1 : 0;
      if (cf_support_ < params_.correlation_lock_frames) return;
    }
    if (!from_init && cf_last_box_.area() > 0) {
      // The filter's box keeps its shape: relock with the shape the lock last had (a colour
      // ellipse that has not settled yet is often too narrow), at the colour filter's size.
      const double s = std::sqrt(at.hx * at.hy);
      const double aspect = std::sqrt(cf_last_box_.height / cf_last_box_.width);
      at.hx = s / aspect;
      at.hy = s * aspect;
    }
    cf_box_ = {at.x - at.hx, at.y - at.hy, 2 * at.hx, 2 * at.hy};
    cf_velocity_ = {0, 0};
    cf_locked_ = cf_.init(bgr, cf_box_);
    cf_support_ = 0;
    cf_takeover_ = 0;
    cf_resize_ = 0;
    cf_young_until_ = from_init ? -1 : frame_index_ + params_.correlation_resize_frames;
    cf_det_ = {};
    if (cf_locked_ && (from_init || cf_ref_rho_ <= 0)) {
      if (!from_init) rhoAt(at, rho_models_);  // from_init: measured at `at` above
      cf_ref_rho_ = bestRho();
    }
    result.correlation_locked = cf_locked_;
  }

  // A young lock whose size the colour filter has disagreed with for correlation_lock_frames
  // frames in a row starts again where the colour filter is, at its size, in the lock's shape
  // (see Params::correlation_resize_frames). True when it did (or could not, and let go).
  bool resizeYoungLock(const cv::Mat& bgr, const Ellipse& colour) {
    if (frame_index_ > cf_young_until_) return false;
    const double ratio =
        std::sqrt(colour.hx * colour.hy / (cf_box_.width / 2 * cf_box_.height / 2));
    const double limit = params_.correlation_resize_ratio;
    // Only a colour estimate over the box: one between two clusters (the target and a
    // look-alike) is no size of either.
    const bool over_box = std::hypot(colour.x - (cf_box_.x + cf_box_.width / 2),
                                     colour.y - (cf_box_.y + cf_box_.height / 2)) <=
                          std::max(cf_box_.width, cf_box_.height) / 2;
    cf_resize_ = over_box && std::isfinite(ratio) && (ratio > limit || ratio * limit < 1)
                     ? cf_resize_ + 1
                     : 0;
    if (cf_resize_ < params_.correlation_lock_frames) return false;
    const double w = cf_box_.width * ratio, h = cf_box_.height * ratio;
    const cv::Rect2d box = {colour.x - w / 2, colour.y - h / 2, w, h};
    cf_resize_ = 0;
    if (!cf_.init(bgr, box)) {  // not a box the filter takes (init() has cleared it)
      unlockCorrelation();
      return true;
    }
    cf_box_ = box;
    cf_det_ = {};
    takeCorrelationEstimate();
    cf_last_box_ = cf_box_;
    cf_last_frame_ = frame_index_;
    return true;
  }

  // Greedy clustering of the weighted samples, heaviest first: a sample joins the first
  // cluster whose seed is within the seed's half axes.
  void hypotheses(TrackResult& result) {
    result.hypotheses.clear();
    if (params_.max_hypotheses <= 0) return;
    const int n = params_.num_particles;
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(),
              [&](int a, int b) { return weights_[a] > weights_[b]; });
    constexpr std::size_t kMaxClusters = 16;
    clusters_.clear();
    for (int i : order_) {
      const EllipseState& s = particles_[i];
      const double w = weights_[i];
      Cluster* into = nullptr;
      for (auto& c : clusters_)
        if (std::abs(s.x - c.seed_x) < c.seed_hx && std::abs(s.y - c.seed_y) < c.seed_hy) {
          into = &c;
          break;
        }
      if (!into) {
        if (clusters_.size() >= kMaxClusters) continue;
        clusters_.push_back({s.x, s.y, s.hx, s.hy, 0, 0, 0, 0, 0});
        into = &clusters_.back();
      }
      into->w += w;
      into->x += w * s.x;
      into->y += w * s.y;
      into->hx += w * s.hx;
      into->hy += w * s.hy;
    }
    std::sort(clusters_.begin(), clusters_.end(),
              [](const Cluster& a, const Cluster& b) { return a.w > b.w; });
    const std::size_t k = std::min<std::size_t>(clusters_.size(), params_.max_hypotheses);
    const auto& sq = sqrt_q_[result.best_model];
    for (std::size_t j = 0; j < k; ++j) {
      const Cluster& c = clusters_[j];
      if (c.w <= 0) break;
      Hypothesis h{c.x / c.w, c.y / c.w, c.hx / c.w, c.hy / c.w, c.w, 0};
      const double visible = hist_.compute(bins_, {h.x, h.y, h.hx, h.hy});
      h.rho = visible >= params_.min_visible_fraction ? hist_.bhattacharyya(sq) : 0.0;
      result.hypotheses.push_back(h);
    }
  }

  struct Cluster {
    double seed_x, seed_y, seed_hx, seed_hy;
    double w, x, y, hx, hy;
  };

  Params params_;
  std::vector<TargetModel> models_;
  std::vector<std::vector<float>> sqrt_q_;
  cv::RNG rng_;
  BinIndexer indexer_;
  EllipseHistogram hist_;
  cv::Mat bins_, converted_;
  cv::Size size_;
  double axis_lo_ = 0.0, axis_hi_ = 1e9;  // from the models' enrolled axes and scale_range

  std::vector<EllipseState> particles_, scratch_;
  std::vector<double> weights_, rho_best_, cumulative_, rho_models_;
  std::vector<char> fresh_, tiles_;  // fresh_: 1 drawn anew this frame, kPinned by the lock
  static constexpr char kPinned = 2;
  std::vector<float> p_scratch_;
  std::vector<int> order_, pick_;
  std::vector<Cluster> clusters_;
  // The colour proposal of this frame (buildProposal).
  cv::Mat small_, small_bins_, proposal_map_, proposal_surround_;
  std::vector<float> image_hist_, ratio_;
  std::vector<double> proposal_cdf_;
  cv::Size proposal_cells_;
  bool proposal_ready_ = false;

  Init pending_init_ = Init::WholeImage;
  std::vector<Ellipse> init_positions_;
  double init_sigma_ = 0;
  std::optional<Hint> hint_;

  int background_frames_done_ = 0;
  std::vector<std::vector<double>> bg_rho_;  // per model, every background ellipse so far
  std::vector<double> mu_, sd_, threshold_;
  std::vector<double> ring_base_;  // per model: ring rho of the initAround ellipse (0: none)
  bool ring_base_pending_ = false;
  std::vector<double> smoothed_;
  // The template cue (updateTemplate): grey image on the converted tiles, the unit-norm
  // template and scratch for one patch.
  cv::Mat gray_;
  std::vector<std::vector<float>> templates_;  // per model, empty until taken
  std::vector<float> patch_;
  bool take_template_from_init_ = false;
  // Background of the target (resetBackgroundHistogram): sqrt of its histogram, the CBWH
  // weights v and per model sqrt(v q') (weightedBhattacharyya).
  std::vector<float> sqrt_bg_, bg_v_;
  std::vector<std::vector<float>> wq_;
  bool weighted_ = false;

  // The layout cue: the filter, whether it holds the target, its box and last detection.
  CorrelationFilter cf_;
  bool cf_locked_ = false;
  std::vector<double> box_rho_;       // rho of the locked box per model
  bool cf_lock_on_init_ = false;      // lock on the initAround() ellipse on the next frame
  int cf_support_ = 0;                // frames in a row the colour filter has found the target
  int cf_takeover_ = 0;               // frames in a row a cluster elsewhere took the weight
  int cf_resize_ = 0;                 // frames in a row the colour size differed (young lock)
  std::int64_t cf_young_until_ = -1;  // the lock may take the colour size until this frame
  double cf_ref_rho_ = 0;             // rho at the first lock (0: never locked since reset())
  cv::Rect2d cf_last_box_;            // the box on the last frame the lock held
  std::int64_t cf_last_frame_ = 0;
  cv::Rect2d cf_box_;
  cv::Point2d cf_velocity_;
  CorrelationFilter::Detection cf_det_;

  TrackStatus status_ = TrackStatus::Searching;
  int found_ = 0;
  EllipseState estimate_, good_;
  bool have_estimate_ = false, have_good_ = false;
  std::int64_t frame_index_ = 0;
  TrackResult last_;
};

std::string Tracker::validate(const Params& p, const std::vector<TargetModel>& models) {
  if (std::string err = checkParams(p); !err.empty()) return err;
  return checkModels(models, p.layout);
}

std::unique_ptr<Tracker> Tracker::create(const Params& params, std::vector<TargetModel> models) {
  if (std::string err = validate(params, models); !err.empty()) throw std::invalid_argument(err);
  return std::make_unique<ParticleFilter>(params, std::move(models));
}

}  // namespace roomcast::tracking

#pragma once
// ParticleFilter: the implementation behind Tracker::create() (tracker.hpp says what it does).
// update() orchestrates the components, once per frame: the samples are resampled, a fraction
// redrawn by the search (SearchProposal, or uniformly) and by the editor's hint (ReinitHint),
// the rest propagated; the correlation lock (CorrelationLock) follows the target and pins a
// fraction at its box; the frame's colour bins are converted where samples look
// (HistogramTileCache), or over the whole frame while the background is measured
// (BackgroundModel); each sample is scored on colour, its surround (BackgroundModel) and the
// grey template (TemplateCue); then E[S], the per-model scores and status, the model and
// template adaptation, the hypotheses (SampleClusterer) and the lock's decisions. Lifecycle and
// threading as Tracker: one thread at a time; no I/O.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/background_model.hpp"
#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/correlation_lock.hpp"
#include "roomcast/tracking/histogram_tile_cache.hpp"
#include "roomcast/tracking/motion_evidence.hpp"
#include "roomcast/tracking/reinit_hint.hpp"
#include "roomcast/tracking/sample_clusterer.hpp"
#include "roomcast/tracking/search_proposal.hpp"
#include "roomcast/tracking/template_cue.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class ParticleFilter final : public Tracker, private CorrelationLock::Evidence {
 public:
  ParticleFilter(const Params& params, std::vector<TargetModel> models);

  std::string setModels(std::vector<TargetModel> models) override;
  void setGeometry(std::optional<GeometryPrior> prior) override { geometry_ = std::move(prior); }
  void setDetections(PersonDetections detections) override;
  const std::vector<TargetModel>& models() const override { return models_; }
  const Params& params() const override { return params_; }

  void reset() override;
  bool initAround(const std::vector<Ellipse>& positions, double position_sigma_px) override;
  bool hintLine(double a, double b, double c, double sigma_px, double fraction,
                cv::Size2d axes) override;
  bool hintPoint(cv::Point2d point, cv::Matx22d cov, double fraction, cv::Size2d axes) override;

  using Tracker::update;
  TrackResult update(const cv::Mat& frame, double time_s) override;

  TrackStatus status() const override { return status_; }
  double personEvidenceAt(const Ellipse& e) const override;
  const std::vector<EllipseState>& particles() const override { return particles_; }
  const std::vector<double>& weights() const override { return weights_; }

 private:
  enum class Init { None, WholeImage, Around };
  // fresh_: 0 propagated, 1 drawn anew this frame, kPinned drawn at the lock's box.
  static constexpr char kPinned = 2;
  static constexpr int kProposalEveryTracking = 3;  // frames

  void installModels(std::vector<TargetModel> models);
  TrackResult unusable(const char* why);

  // The samples (particle_filter.cpp).
  cv::Size2d searchAxes() const;
  cv::Size2d enrolledAxes() const;
  void buildProposal(const cv::Mat& bgr);
  void drawUniform(EllipseState& s);
  void drawSearch(EllipseState& s);
  void initialise();
  const std::vector<int>& pickDistinct(int k);
  void resample();
  bool applyHint();
  void drawAtLock();
  void propagate(EllipseState& s);
  void constrain(EllipseState& s);

  // The frame's scores and what follows from them.
  void convertBins(const cv::Mat& bgr);
  void rhosAt(const Ellipse& e, std::vector<double>& rho);
  void measure();
  void estimate();
  Ellipse colourEstimate() const;
  EllipseState weightedSum(bool skip_pinned, double& w) const;
  void scoreEstimate(TrackResult& result, const Ellipse& at);
  void updateMotion(const cv::Mat& bgr, double time_s);
  void scoreEvidence(TrackResult& result);
  void updateStatus(TrackResult& result);
  void adapt(const TrackResult& result);
  void hypotheses(TrackResult& result);
  void learnCorrelation(const cv::Mat& bgr, TrackResult& result, const Ellipse& colour);
  double bestRho() const;

  // CorrelationLock::Evidence, on the frame update() is working on.
  void cover(const Ellipse& e) override;
  const std::vector<double>& rhoAt(const Ellipse& e) override;

  Params params_;
  std::vector<TargetModel> models_;
  std::vector<std::vector<float>> sqrt_q_;
  cv::RNG rng_;
  EllipseHistogram hist_;
  cv::Mat converted_;
  const cv::Mat* frame_ = nullptr;  // the BGR frame during update()
  cv::Size size_;
  double axis_lo_ = 0.0, axis_hi_ = 1e9;  // from the models' enrolled axes and scale_range

  std::vector<EllipseState> particles_, scratch_;
  std::vector<double> weights_, cumulative_, rho_models_;
  std::vector<char> fresh_;
  std::vector<float> p_scratch_;
  std::vector<int> pick_;

  Init pending_init_ = Init::WholeImage;
  std::vector<Ellipse> init_positions_;
  double init_sigma_ = 0;
  std::optional<ReinitHint> hint_;

  // The components.
  SearchProposal proposal_;
  HistogramTileCache tiles_;
  BackgroundModel background_;
  TemplateCue template_;
  CorrelationLock lock_;
  SampleClusterer clusterer_;
  std::optional<GeometryPrior> geometry_;
  MotionEvidence motion_;

  // Motion evidence: the frame's time and the one before, seconds since E[S] last had
  // evidence, and the weight factor of each sample this frame.
  double time_s_ = 0, dt_s_ = 0;
  bool have_time_ = false, spread_next_ = false;
  double evidence_age_s_ = 0;
  // The target left the image (E[S] or the lock's box mostly outside it while tracking): until
  // E[S] is back inside with evidence it is timed out (TrackResult::evidence_timed_out).
  bool exited_ = false;
  Ellipse last_box_;  // last frame's E[S], and the fraction of its box inside the image
  double last_inside_ = 1.0;
  bool have_last_box_ = false;
  std::vector<double> evidence_factor_;
  // Person detector runs (setDetections()), newest last; a run is fresh while its frame is at
  // most detector_hold_s before this one and of this frame's size. detections_ holds what the
  // fresh runs found, for this frame (collectDetections()); detector_fresh_: any run is fresh
  // (a run that found nobody does not take back what an earlier fresh run found: the
  // detector misses a person it found a moment ago on one frame in three).
  std::vector<PersonDetections> detector_runs_;
  PersonDetections detections_;
  bool detector_fresh_ = false;
  void collectDetections();

  std::vector<double> smoothed_;
  TrackStatus status_ = TrackStatus::Searching;
  int found_ = 0;
  EllipseState estimate_, good_;
  bool have_estimate_ = false, have_good_ = false;
  std::int64_t frame_index_ = 0;
  TrackResult last_;
};

}  // namespace roomcast::tracking

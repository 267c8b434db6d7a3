// Tracker's free and static functions: the status names, parameter validation and the factory
// (the implementation is ParticleFilter, particle_filter.hpp).
#include "roomcast/tracking/tracker.hpp"

#include <cmath>
#include <stdexcept>

#include "particle_filter.hpp"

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

std::string Tracker::validate(const Params& p, const std::vector<TargetModel>& models) {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (p.num_particles < 1 || p.num_particles > 100000)
    return "num_particles must be in [1, 100000]";
  if (!(p.weight_sigma > 0) || !std::isfinite(p.weight_sigma)) return "weight_sigma must be > 0";
  if (!nonneg(p.noise_position_px) || !nonneg(p.noise_velocity_px) || !nonneg(p.noise_axes_px) ||
      !nonneg(p.noise_scale_rate))
    return "noise values must be finite and >= 0";
  if (!(p.kickoff_fraction > 0 && p.kickoff_fraction <= 1))
    return "kickoff_fraction must be in (0, 1]";
  if (!nonneg(p.appearance_k_sigma)) return "appearance_k_sigma must be >= 0";
  if (!(p.appearance_min_rho >= 0 && p.appearance_min_rho <= 1))
    return "appearance_min_rho must be in [0, 1]";
  if (!p.layout.valid()) return "histogram layout " + p.layout.describe() + " is invalid";
  if (!(p.adapt_alpha >= 0 && p.adapt_alpha <= 1)) return "adapt_alpha must be in [0, 1]";
  if (!(p.similarity_smoothing >= 0 && p.similarity_smoothing < 1))
    return "similarity_smoothing must be in [0, 1)";
  if (!(p.search_fraction >= 0 && p.search_fraction <= 1) ||
      !(p.tracking_search_fraction >= 0 && p.tracking_search_fraction <= 1))
    return "search fractions must be in [0, 1]";
  if (!(p.velocity_damping >= 0 && p.velocity_damping <= 1))
    return "velocity_damping must be in [0, 1]";
  if (p.background_frames < 1) return "background_frames must be >= 1";
  if (!(p.surround_weight >= 0 && p.surround_weight <= 1) ||
      !(p.surround_scale >= 1 && p.surround_scale <= 4))
    return "surround_weight must be in [0, 1] and surround_scale in [1, 4]";
  if (!(p.min_axis_px > 0) || !(p.max_axis_fraction > 0 && p.max_axis_fraction <= 1) ||
      !(p.max_aspect >= 1))
    return "axis limits are invalid";
  if (!(p.scale_range == 0 || p.scale_range >= 1)) return "scale_range must be 0 or >= 1";
  if (!(p.search_proposal_fraction >= 0 && p.search_proposal_fraction <= 1) ||
      p.proposal_step_px < 1 || p.proposal_step_px > 64)
    return "search_proposal_fraction must be in [0, 1] and proposal_step_px in [1, 64]";
  if (!(p.background_weighting >= 0 && p.background_weighting <= 1) ||
      !(p.background_scale > 1 && p.background_scale <= 4))
    return "background_weighting must be in [0, 1] and background_scale in (1, 4]";
  if (!(p.surround_background_weight >= 0 && p.surround_background_weight <= 1))
    return "surround_background_weight must be in [0, 1]";
  if (!(p.min_visible_fraction >= 0 && p.min_visible_fraction <= 1))
    return "min_visible_fraction must be in [0, 1]";
  if (!(p.template_weight >= 0 && p.template_weight <= 10) ||
      !(p.template_adapt_alpha >= 0 && p.template_adapt_alpha <= 1) ||
      !(p.template_adapt_min_ncc >= -1 && p.template_adapt_min_ncc <= 1))
    return "template_weight must be in [0, 10], template_adapt_alpha in [0, 1] and "
           "template_adapt_min_ncc in [-1, 1]";
  if (!(p.correlation_learning_rate >= 0 && p.correlation_learning_rate <= 0.5) ||
      p.correlation_lock_frames < 1 ||
      !(p.correlation_sample_fraction >= 0 && p.correlation_sample_fraction <= 1) ||
      !(p.correlation_min_psr >= 0) || !(p.correlation_learn_psr >= 0) ||
      !(p.correlation_rho_margin >= 0 && p.correlation_rho_margin <= 1) ||
      !(p.correlation_takeover_margin >= 0 && p.correlation_takeover_margin <= 1) ||
      p.correlation_scale_every < 1 || p.correlation_learn_every < 1 ||
      p.correlation_resize_frames < 0 ||
      !(p.correlation_resize_ratio >= 1 && p.correlation_resize_ratio <= 4))
    return "correlation_learning_rate must be in [0, 0.5], correlation_lock_frames, "
           "correlation_scale_every and correlation_learn_every >= 1, "
           "correlation_sample_fraction and the margins in [0, 1], the psr thresholds >= 0, "
           "correlation_resize_frames >= 0 and correlation_resize_ratio in [1, 4]";
  return checkModels(models, p.layout);
}

std::unique_ptr<Tracker> Tracker::create(const Params& params, std::vector<TargetModel> models) {
  if (std::string err = validate(params, models); !err.empty()) throw std::invalid_argument(err);
  return std::make_unique<ParticleFilter>(params, std::move(models));
}

}  // namespace roomcast::tracking

#include "roomcast/common/tracker_params.hpp"

#include <cstdint>

namespace roomcast {

v1::TrackerParams trackerParams(const TrackerSection& t) {
  v1::TrackerParams p;
  p.set_num_particles(static_cast<std::uint32_t>(t.num_particles));
  p.set_weight_sigma(static_cast<float>(t.weight_sigma));
  p.set_noise_position_px(static_cast<float>(t.noise_position_px));
  p.set_noise_velocity_px(static_cast<float>(t.noise_velocity_px));
  p.set_noise_axes_px(static_cast<float>(t.noise_axes_px));
  p.set_noise_scale_rate(static_cast<float>(t.noise_scale_rate));
  p.set_kickoff_fraction(static_cast<float>(t.kickoff_fraction));
  p.set_appearance_k_sigma(static_cast<float>(t.appearance_k_sigma));
  p.set_bins_per_channel(static_cast<std::uint32_t>(t.bins_per_channel));
  p.set_adapt_alpha(static_cast<float>(t.adapt_alpha));
  p.set_adapt_min_rho(static_cast<float>(t.adapt_min_rho));
  p.set_adapt_front(t.adapt_front);
  p.set_similarity_smoothing(static_cast<float>(t.similarity_smoothing));
  p.set_color_space(t.color_space);
  p.set_appearance_min_rho(static_cast<float>(t.appearance_min_rho));
  p.set_search_fraction(static_cast<float>(t.search_fraction));
  p.set_surround_weight(static_cast<float>(t.surround_weight));
  p.set_tracking_search_fraction(static_cast<float>(t.tracking_search_fraction));
  p.set_scale_range(static_cast<float>(t.scale_range));
  p.set_surround_scale(static_cast<float>(t.surround_scale));
  p.set_surround_background_weight(static_cast<float>(t.surround_background_weight));
  p.set_background_weighting(static_cast<float>(t.background_weighting));
  p.set_background_scale(static_cast<float>(t.background_scale));
  p.set_search_proposal_fraction(static_cast<float>(t.search_proposal_fraction));
  p.set_proposal_step_px(static_cast<std::uint32_t>(t.proposal_step_px));
  p.set_template_weight(static_cast<float>(t.template_weight));
  p.set_template_adapt_alpha(static_cast<float>(t.template_adapt_alpha));
  p.set_correlation_learning_rate(static_cast<float>(t.correlation_learning_rate));
  p.set_template_adapt_min_ncc(static_cast<float>(t.template_adapt_min_ncc));
  return p;
}

}  // namespace roomcast

// Tracker's free and static functions: the status names, parameter validation and the factory
// (the implementation is ParticleFilter, particle_filter.hpp).
#include "roomcast/tracking/tracker.hpp"

#include <cmath>
#include <stdexcept>

#include "particle_filter.hpp"
#include "roomcast/tracking/model_io.hpp"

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
  if (std::string err = checkParams(p); !err.empty()) return err;
  return checkModels(models, p.layout);
}

std::unique_ptr<Tracker> Tracker::create(const Params& params, std::vector<TargetModel> models) {
  if (std::string err = validate(params, models); !err.empty()) throw std::invalid_argument(err);
  return std::make_unique<ParticleFilter>(params, std::move(models));
}

}  // namespace roomcast::tracking

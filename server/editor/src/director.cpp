#include "roomcast/editor/director.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace roomcast::editor {

Director::Director(DirectorParams params, std::vector<std::string> camera_ids)
    : params_(std::move(params)), ids_(std::move(camera_ids)) {
  wide_ = params_.wide_camera;
  if (std::find(ids_.begin(), ids_.end(), wide_) == ids_.end())
    wide_ = ids_.empty() ? std::string() : ids_.front();
  for (const auto& id : ids_) tracks_[id];
}

bool Director::onAirUsable(std::int64_t now_us) const {
  auto it = tracks_.find(on_air_);
  if (it == tracks_.end() || !it->second.online) return false;
  const Track& t = it->second;
  if (t.tracking) return true;
  return t.last_tracking_us &&
         static_cast<double>(now_us - *t.last_tracking_us) <= params_.lost_grace_s * 1e6;
}

Cut Director::makeCut(std::int64_t now_us, const std::string& to, std::string reason) {
  Cut cut;
  cut.time_us = now_us;
  cut.from = on_air_;
  cut.to = to;
  cut.reason = std::move(reason);
  if (auto it = tracks_.find(on_air_); it != tracks_.end()) cut.rho_from = it->second.rho;
  if (auto it = tracks_.find(to); it != tracks_.end()) cut.rho_to = it->second.rho;
  on_air_ = to;
  shot_start_us_ = now_us;
  for (auto& [id, t] : tracks_) t.beating_since_us.reset();
  cuts_.push_back(cut);
  return cut;
}

std::optional<Cut> Director::update(std::int64_t now_us, const std::vector<CameraView>& views) {
  if (ids_.empty()) return std::nullopt;
  for (auto& [id, t] : tracks_) {
    t.online = false;
    t.tracking = false;
    t.degraded = false;
  }
  // Degraded: now, or within degraded_hold_s (a camera whose delay hovers about the
  // registry's limit flips between online and degraded every few seconds). While a camera
  // that is not degraded tracks, a degraded one counts as not tracking.
  const auto degraded_hold_us = static_cast<std::int64_t>(params_.degraded_hold_s * 1e6);
  bool healthy_tracks = false;
  // An unconfirmed camera (its tracker holds something where the cameras' consensus puts
  // no head) counts as not tracking while a camera that is not unconfirmed tracks.
  bool plausible_tracks = false;
  for (const auto& v : views)
    if (v.online && v.tracking && !v.unconfirmed && tracks_.count(v.camera_id))
      plausible_tracks = true;
  for (const auto& v : views) {
    auto it = tracks_.find(v.camera_id);
    if (it == tracks_.end() || !v.online) continue;
    Track& t = it->second;
    if (v.degraded) t.last_degraded_us = now_us;
    t.degraded = t.last_degraded_us && now_us - *t.last_degraded_us <= degraded_hold_us;
    if (v.tracking && !t.degraded) healthy_tracks = true;
  }
  for (const auto& v : views) {
    auto it = tracks_.find(v.camera_id);
    if (it == tracks_.end()) continue;  // not a camera of this room
    Track& t = it->second;
    t.online = v.online;
    t.tracking = v.online && v.tracking && !(t.degraded && healthy_tracks) &&
                 !(v.unconfirmed && plausible_tracks);
    t.rho = std::clamp(v.rho_front, 0.0, 1.0);
    t.score = t.rho;
    if (const auto a = face_angle_deg_.find(v.camera_id);
        params_.face_angle_weight > 0 && a != face_angle_deg_.end() && std::isfinite(a->second))
      t.score += params_.face_angle_weight * std::cos(a->second * 3.14159265358979323846 / 180.0);
    if (t.tracking) t.last_tracking_us = now_us;
  }
  const auto hold_us = static_cast<std::int64_t>(params_.switch_hold_s * 1e6);
  for (auto& [id, t] : tracks_) {
    if (!t.tracking)
      t.tracking_since_us.reset();
    else if (!t.tracking_since_us)
      t.tracking_since_us = now_us;
    // Every camera gets a sample at every update, so the cameras' samples pair up by index.
    // The oldest one kept is the newest at or before now - hold: the samples span the hold.
    t.recent.push_back({now_us, t.score, t.tracking});
    while (t.recent.size() >= 2 && t.recent[1].time_us <= now_us - hold_us) t.recent.pop_front();
  }

  // The best tracking camera, by rho against the front model.
  auto bestTracking = [&](bool exclude_on_air) -> std::string {
    std::string best;
    double best_rho = -1;
    for (const auto& id : ids_) {
      const Track& t = tracks_.at(id);
      if (!t.tracking || (exclude_on_air && id == on_air_)) continue;
      if (t.score > best_rho) {
        best_rho = t.score;
        best = id;
      }
    }
    return best;
  };

  auto anyOnline = [&] {
    return std::any_of(ids_.begin(), ids_.end(),
                       [&](const auto& id) { return tracks_.at(id).online; });
  };

  if (on_air_.empty()) {
    const std::string best = bestTracking(false);
    if (!best.empty())
      return makeCut(now_us, best,
                     fmt::format("first shot: {} tracks with the best front rho {:.3f}", best,
                                 tracks_.at(best).rho));
    // No camera is online yet (the editor started before its workers): no shot, rather than
    // one on a camera that is not there (it cut away at once, "went offline").
    if (!anyOnline()) return std::nullopt;
    if (tracks_.at(wide_).online)
      return makeCut(now_us, wide_,
                     fmt::format("first shot: nobody tracks, wide camera {}", wide_));
    const std::string first = *std::find_if(ids_.begin(), ids_.end(),
                                            [&](const auto& id) { return tracks_.at(id).online; });
    return makeCut(now_us, first,
                   fmt::format("first shot: nobody tracks and the wide camera {} is offline: {}",
                               wide_, first));
  }

  const Track& on = tracks_.at(on_air_);
  const bool usable = onAirUsable(now_us);
  for (const auto& id : ids_) {
    Track& t = tracks_.at(id);
    const bool beating =
        id != on_air_ && t.tracking && (!usable || t.score > on.score + params_.switch_margin);
    if (!beating)
      t.beating_since_us.reset();
    else if (!t.beating_since_us)
      t.beating_since_us = now_us;
  }

  // The on-air camera went away: there is no picture, so this cut ignores the minimum
  // shot length (the only one that does).
  if (!on.online) {
    std::string to = bestTracking(true);
    if (to.empty() && tracks_.at(wide_).online && wide_ != on_air_) to = wide_;
    if (to.empty()) return std::nullopt;
    return makeCut(now_us, to, fmt::format("{} went offline", on_air_));
  }

  const double shot_s = static_cast<double>(now_us - shot_start_us_) * 1e-6;
  if (shot_s < params_.min_shot_s) return std::nullopt;

  // Who qualifies: with a usable on-air camera, a challenger that led it over the hold (see
  // ledForHold), ranked by its mean score; without one, any camera tracking for the hold.
  std::string best;
  double best_rank = 0, best_mean = 0, best_on_mean = 0;
  for (const auto& id : ids_) {
    if (id == on_air_) continue;
    const Track& t = tracks_.at(id);
    double mean = t.score, on_mean = 0;
    if (usable) {
      if (!ledForHold(id, now_us, mean, on_mean)) continue;
    } else if (!t.beating_since_us || now_us - *t.beating_since_us < hold_us) {
      continue;
    }
    if (best.empty() || mean > best_rank) {
      best = id;
      best_rank = mean;
      best_mean = mean;
      best_on_mean = on_mean;
    }
  }
  if (!best.empty() && usable) {
    // A better challenger is still proving itself: wait for it rather than cut to the
    // lesser one now and be held there by the minimum shot length (measured on the
    // classroom: the wide camera qualified 0.1 s before the frontal one and held the
    // programme for 2 s).
    for (const auto& id : ids_) {
      const Track& c = tracks_.at(id);
      if (id != best && c.beating_since_us &&
          c.score > tracks_.at(best).score + params_.switch_margin)
        return std::nullopt;
    }
  }
  if (!best.empty()) {
    const Track& t = tracks_.at(best);
    if (usable)
      return makeCut(
          now_us, best,
          fmt::format("{} front rho {:.3f} beat {} ({:.3f}): ahead for {:.2f} s, by {:.3f} on "
                      "average (more than {:.3f})",
                      best, t.rho, on_air_, on.rho, params_.switch_hold_s, best_mean - best_on_mean,
                      params_.switch_margin));
    const double held_s = static_cast<double>(now_us - *t.beating_since_us) * 1e-6;
    return makeCut(
        now_us, best,
        fmt::format("{} {}; {} tracks (front rho {:.3f}) for {:.2f} s", on_air_,
                    on.degraded ? "is degraded (late, lossy or slow)" : "lost the target", best,
                    t.rho, held_s));
  }
  if (!usable && on_air_ != wide_ && tracks_.at(wide_).online && bestTracking(false).empty())
    return makeCut(
        now_us, wide_,
        fmt::format("nobody tracks ({} lost the target): wide camera {}", on_air_, wide_));
  return std::nullopt;
}

bool Director::ledForHold(const std::string& id, std::int64_t now_us, double& mean,
                          double& on_mean) const {
  const Track& c = tracks_.at(id);
  const Track& on = tracks_.at(on_air_);
  const auto hold_us = static_cast<std::int64_t>(params_.switch_hold_s * 1e6);
  if (!c.tracking_since_us || now_us - *c.tracking_since_us < hold_us) return false;
  double sum = 0, on_sum = 0;
  int n = 0, on_n = 0;
  for (std::size_t i = 0; i < c.recent.size(); ++i) {
    if (!c.recent[i].tracking) return false;
    const double v = c.recent[i].score;
    sum += v;
    ++n;
    // The on-air camera counts with its score even while it has lost the target (it is
    // still usable within lost_grace_s, and its estimate may still show the face).
    if (i >= on.recent.size()) continue;
    const double o = on.recent[i].score;
    if (v <= o) return false;  // behind at one moment of the span: not led throughout
    on_sum += o;
    ++on_n;
  }
  if (n == 0) return false;
  mean = sum / n;
  on_mean = on_n > 0 ? on_sum / on_n : 0.0;
  return mean > on_mean + params_.switch_margin;
}

double Director::shortestShotS() const {
  double shortest = -1;
  for (std::size_t i = 1; i < cuts_.size(); ++i) {
    const double s = static_cast<double>(cuts_[i].time_us - cuts_[i - 1].time_us) * 1e-6;
    if (shortest < 0 || s < shortest) shortest = s;
  }
  return shortest;
}

}  // namespace roomcast::editor

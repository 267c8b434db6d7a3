#include "roomcast/editor/state_reporter.hpp"

#include <algorithm>
#include <cmath>

#include "roomcast/common/framing.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;
using nlohmann::json;

namespace {

constexpr double kHistoryHz = 4.0;       // rho samples per second for the dashboard plot
constexpr double kHistoryS = 60.0;       // the plot's time span
constexpr double kIngressWindowS = 5.0;  // ingress rate averaged over this

}  // namespace

StateReporter::StateReporter(EditorParts parts, EditorCounters& counters)
    : parts_(parts), counters_(counters) {}

void StateReporter::tick(EditorTime now) {
  // Ingress bytes: accumulate every peer's growth since the last tick.
  for (const auto& [id, peer] : parts_.peers.all()) {
    if (!peer.link.bytes_in) continue;
    const std::uint64_t total = peer.link.bytes_in();
    std::uint64_t& seen = peer_bytes_[id];
    counters_.ingress_bytes += total - std::min(total, seen);
    seen = total;
  }
  ingress_samples_.emplace_back(now.mono_us, counters_.ingress_bytes);
  while (ingress_samples_.size() > 2 && now.mono_us - ingress_samples_.front().first >
                                            static_cast<std::int64_t>(kIngressWindowS * 1e6))
    ingress_samples_.pop_front();
  if (now.mono_us >= next_history_us_) {
    next_history_us_ = now.mono_us + static_cast<std::int64_t>(1e6 / kHistoryHz);
    for (const auto& cam : parts_.registry.ids()) {
      const auto* r = parts_.registry.entry(cam)->latest();
      const bool live = parts_.registry.entry(cam)->connected && r;
      auto& h = rho_history_[cam];
      h.emplace_back(now.mono_us, live ? static_cast<float>(frontRho(*r)) : -1.0f);
      while (!h.empty() &&
             now.mono_us - h.front().first > static_cast<std::int64_t>(kHistoryS * 1e6))
        h.pop_front();
    }
  }
}

void StateReporter::onClose(PeerId id, const Peer& peer) {
  if (peer.link.bytes_in) {
    const std::uint64_t total = peer.link.bytes_in();
    counters_.ingress_bytes += total - std::min(total, peer_bytes_[id]);
  }
  peer_bytes_.erase(id);
}

double StateReporter::ingressBytesPerS() const {
  if (ingress_samples_.size() < 2) return 0;
  const auto& a = ingress_samples_.front();
  const auto& b = ingress_samples_.back();
  if (b.first <= a.first) return 0;
  return static_cast<double>(b.second - a.second) * 1e6 / static_cast<double>(b.first - a.first);
}

std::vector<CameraMetrics> StateReporter::cameraMetrics(EditorTime now) const {
  std::vector<CameraMetrics> out;
  for (const auto& id : parts_.registry.ids()) {
    const CameraEntry* e = parts_.registry.entry(id);
    const CameraHealth h = parts_.registry.health(id, now.wall_us);
    CameraMetrics m;
    m.id = id;
    m.state = h.state;
    m.counters = e->counters;
    m.fps = h.fps;
    if (const Peer* p = parts_.peers.worker(id))
      m.full_frames = p->full_frames_sent.value_or(false);
    if (const auto* r = e->latest()) {
      m.rho_front = frontRho(*r);
      m.status = r->status();
    }
    out.push_back(std::move(m));
  }
  return out;
}

json StateReporter::cameraJson(const std::string& id, EditorTime now) const {
  const CameraEntry* e = parts_.registry.entry(id);
  const CameraHealth h = parts_.registry.health(id, now.wall_us);
  json c;
  c["id"] = id;
  c["status"] = toString(h.state);
  c["reason"] = h.reason;
  c["fps"] = std::round(h.fps * 10) / 10;
  c["report_age_s"] = h.report_age_s;
  c["delay_ms"] = h.delay_ms_p50;
  c["on_air"] = id == parts_.direction.onAir();
  const EpipolarCoordinator& coord = parts_.direction.coordinator();
  c["agreement"] = toString(coord.agreement(id, now.wall_us));
  if (const auto r = coord.consensus().residual_px.find(id);
      r != coord.consensus().residual_px.end() &&
      coord.agreement(id, now.wall_us) != Agreement::Unknown)
    c["consensus_residual_px"] = std::round(r->second * 10) / 10;
  c["learning"] = parts_.ingest.learner().stateJson(id);
  c["viewers"] = parts_.outputs.viewers ? parts_.outputs.viewers(id) : 0;
  const Peer* worker = parts_.peers.worker(id);
  c["full_frames"] = worker && worker->full_frames_sent.value_or(false);
  if (e->hello) {
    c["width"] = e->hello->width_px();
    c["height"] = e->hello->height_px();
    c["source"] = e->hello->source_uri();
    c["hostname"] = e->hello->hostname();
  }
  json rho = json::object(), rho_s = json::object();
  if (const auto* r = e->latest()) {
    c["track_status"] = trackStatusName(r->status());
    c["seq"] = r->seq();
    c["capture_time_us"] = r->capture_time_us();
    c["best_view"] = r->best_view();
    c["found_fraction"] = r->found_fraction();
    c["processing_ms"] = r->processing_ms();
    c["hint_applied"] = r->hint_applied();
    if (r->geometry_distance_m() >= 0) c["geometry_distance_m"] = r->geometry_distance_m();
    c["person_evidence"] = r->person_evidence();  // -1: cue off or unavailable
    c["evidence_age_s"] = r->evidence_age_s();
    const auto& s = r->estimate();
    c["estimate"] = {{"x", s.x_px()}, {"y", s.y_px()}, {"hx", s.hx_px()}, {"hy", s.hy_px()}};
    for (const auto& sc : r->scores()) {
      rho[sc.view()] = sc.rho();
      rho_s[sc.view()] = sc.rho_smoothed();
    }
    c["frames_dropped"] = r->frames_dropped();
  } else {
    c["track_status"] = "none";
  }
  c["rho"] = rho;
  c["rho_smoothed"] = rho_s;
  c["thumbnail_age_s"] =
      e->thumbnail ? static_cast<double>(now.wall_us - e->thumbnail->received_us) * 1e-6 : -1.0;
  c["counters"] = {{"reports", e->counters.reports},
                   {"rejected", e->counters.reports_rejected + e->counters.frames_rejected},
                   {"images_rejected", e->counters.images_rejected},
                   {"thumbnails", e->counters.thumbnails},
                   {"full_frames", e->counters.full_frames},
                   {"head_crops", e->counters.head_crops},
                   {"hints", e->counters.hints_sent},
                   {"connects", e->counters.connects}};
  json hist = json::array();
  if (auto it = rho_history_.find(id); it != rho_history_.end())
    for (const auto& [t, v] : it->second)
      hist.push_back({std::round(static_cast<double>(t - now.mono_us) * 1e-4) / 100,
                      v < 0 ? json(nullptr) : json(v)});
  c["rho_history"] = hist;  // [[seconds relative to now, front rho or null], ...]
  return c;
}

json StateReporter::headPoseJson(EditorTime now) const {
  const HeadPoseService* head_pose = parts_.direction.headPose();
  json j;
  j["enabled"] = head_pose != nullptr;
  if (!head_pose) return j;
  const HeadPoseSnapshot s = head_pose->snapshot();
  auto vec = [](const cv::Vec3d& v) {
    return json::array(
        {std::round(v[0] * 1e4) / 1e4, std::round(v[1] * 1e4) / 1e4, std::round(v[2] * 1e4) / 1e4});
  };
  const auto& pair = parts_.direction.headPair();
  j["pair"] = json::array({pair[0], pair[1]});
  j["status"] = s.status;
  j["current"] = parts_.direction.headPoseCurrent();
  j["reliable"] = s.reliable;
  j["reliability"] = s.reliability;
  if (!s.reliable && !s.why_lost.empty()) j["why_lost"] = s.why_lost;
  j["ms"] = s.ms;
  if (s.has_pose) {
    j["age_s"] = static_cast<double>(now.wall_us - s.capture_time_us) * 1e-6;
    j["capture_time_us"] = s.capture_time_us;
    j["position_m"] = vec(s.position_m);
    j["forward"] = vec(s.forward);
    j["right"] = vec(s.right);
    j["up"] = vec(s.up);
    j["yaw_deg"] = s.yaw_deg;
    j["pitch_deg"] = s.pitch_deg;
    json angles = json::object();
    for (const auto& [id, a] : s.face_angle_deg) angles[id] = std::round(a * 10) / 10;
    j["face_angle_deg"] = angles;
  }
  if (!s.last_error.empty()) j["last_acquisition_error"] = s.last_error;
  const auto& n = s.counters;
  j["counters"] = {{"crops", n.crops},
                   {"crops_dropped", n.crops_dropped},
                   {"crops_rejected", n.crops_rejected},
                   {"images_rejected", n.images_rejected},
                   {"decode_errors", n.decode_errors},
                   {"errors", n.errors},
                   {"pairs", n.pairs},
                   {"acquisitions", n.acquisitions},
                   {"acquisition_failures", n.acquisition_failures},
                   {"reliable", n.reliable},
                   {"lost", n.lost},
                   {"poses_rejected", n.poses_rejected},
                   {"recoveries", n.recoveries},
                   {"pair_changes", n.pair_changes}};
  return j;
}

void StateReporter::addPeers(json& state, EditorTime now) const {
  const input::MouseService* mouse = parts_.handhelds.mouse();
  state["handhelds"] = mouse ? mouse->stateJson(now.mono_us) : json(nullptr);
  json face_handhelds = json::array();
  for (const auto& [pid, p] : parts_.peers.all()) {
    if (p.closing || p.role != PeerRole::Handheld || p.mode != "face") continue;
    json entry = {{"name", p.name}, {"device_id", p.auth_identity}, {"faces", p.faces}};
    if (p.last_face) {
      const auto& f = *p.last_face;
      entry["last"] = {{"x_px", f.x_px()},
                       {"y_px", f.y_px()},
                       {"width_px", f.width_px()},
                       {"height_px", f.height_px()},
                       {"angle_deg", f.angle_deg()},
                       {"roll_deg", f.roll_deg()},
                       {"age_s", static_cast<double>(now.mono_us - p.last_face_mono_us) * 1e-6}};
    }
    face_handhelds.push_back(std::move(entry));
  }
  state["face_handhelds"] = std::move(face_handhelds);
  json paired = json::array();
  if (const PairedDevices* devices = parts_.auth.devices())
    for (const auto& d : devices->list()) {
      bool connected = false;
      for (const auto& [pid, p] : parts_.peers.all())
        if (!p.closing && p.role == PeerRole::Handheld && p.auth_identity == d.id) connected = true;
      paired.push_back({{"id", d.id},
                        {"name", d.name},
                        {"paired_unix_s", d.paired_unix_s},
                        {"connected", connected}});
    }
  state["paired_handhelds"] = std::move(paired);
  const PairingCode* pairing = parts_.auth.pairing();
  state["pairing"] = {{"enabled", pairing != nullptr},
                      {"code", pairing ? pairing->shown(now.mono_us) : std::string()},
                      {"expires_in_s", pairing ? pairing->expiresInS(now.mono_us) : 0.0},
                      {"open", pairing && pairing->isOpen(now.mono_us)},
                      {"wrong_codes", pairing ? pairing->wrongCodes() : 0},
                      {"locked_sources", pairing ? pairing->lockedSources(now.mono_us) : 0}};
  state["auth"] = {{"workers_need_secret", parts_.auth.workersNeedSecret()},
                   {"ok", counters_.auth_ok},
                   {"failures", counters_.auth_failures},
                   {"unauthenticated", counters_.unauthenticated},
                   {"pairings", counters_.pairings},
                   {"pairing_failures", counters_.pairing_failures},
                   {"pairing_wrong_codes", counters_.pairing_wrong_codes}};
}

json StateReporter::operatorJson() const {
  const Direction& direction = parts_.direction;
  const Director& director = direction.director();
  json j;
  j["mode"] = toString(direction.operatorMode());
  j["manual"] = direction.operatorMode() != OperatorMode::Automatic;
  if (direction.operatorMode() == OperatorMode::Pinned) j["pinned"] = direction.pinnedCamera();
  j["automatic"] = director.onAir();  // what the director would put on air now
  j["automatic_shot_s"] =
      director.onAir().empty()
          ? 0.0
          : static_cast<double>(direction.directorClockUs() - director.shotStartUs()) * 1e-6;
  if (!director.cuts().empty()) j["automatic_reason"] = director.cuts().back().reason;
  j["by"] = direction.operatorBy();
  j["since_s"] =
      direction.operatorSinceUs() == 0
          ? json(nullptr)
          : json(static_cast<double>(direction.directorClockUs() - direction.operatorSinceUs()) *
                 1e-6);
  if (!direction.operatorNote().empty()) j["note"] = direction.operatorNote();
  j["actions"] = counters_.operator_actions;
  j["refused"] = counters_.operator_refused;
  return j;
}

json StateReporter::stateJson(EditorTime now) const {
  const Direction& direction = parts_.direction;
  const Director& director = direction.director();
  json state;
  state["room"] = parts_.room.name;
  state["time_us"] = now.wall_us;
  state["on_air"] = direction.onAir();
  state["programme_camera"] = direction.programmeCamera();
  state["wide_camera"] = director.wideCamera();
  state["shot_s"] =
      direction.onAir().empty()
          ? 0.0
          : static_cast<double>(direction.directorClockUs() - direction.shotStartUs()) * 1e-6;
  state["operator"] = operatorJson();
  state["models"] = json::array();
  for (const auto& m : parts_.ingest.models()) state["models"].push_back(m.view());
  state["enrolment"] = parts_.ingest.enrolmentJson();
  state["enrolment"]["requests"] = counters_.enrolments;
  state["enrolment"]["refused"] = counters_.enrol_refused;
  json cams = json::array();
  for (const auto& id : parts_.registry.ids()) cams.push_back(cameraJson(id, now));
  state["cameras"] = std::move(cams);
  state["head_pose"] = headPoseJson(now);
  {
    const EpipolarCoordinator& coord = direction.coordinator();
    const Consensus& cs = coord.consensus();
    const bool current = cs.valid && now.wall_us - cs.time_us <= 1'000'000;
    json consensus = {{"valid", current}, {"rounds", coord.consensusRounds()}};
    if (current) {
      consensus["head_m"] = {cs.head_m[0], cs.head_m[1], cs.head_m[2]};
      consensus["agreeing"] = cs.agreeing;
      consensus["continues_track"] = cs.continues_track;
      consensus["age_s"] = static_cast<double>(now.wall_us - cs.time_us) * 1e-6;
    }
    state["consensus"] = std::move(consensus);
  }
  json cuts = json::array();
  const auto& all = direction.cuts();
  const std::size_t first = all.size() > 100 ? all.size() - 100 : 0;
  for (std::size_t i = first; i < all.size(); ++i) {
    const Cut& c = all[i];
    cuts.push_back({{"time_us", c.time_us},
                    {"age_s", static_cast<double>(now.wall_us - c.time_us) * 1e-6},
                    {"from", c.from},
                    {"to", c.to},
                    {"reason", c.reason},
                    {"rho_from", c.rho_from},
                    {"rho_to", c.rho_to}});
    if (!c.detail.empty()) cuts.back()["detail"] = c.detail;
  }
  state["cuts"] = std::move(cuts);
  state["cuts_total"] = all.size();
  const Programme& programme = direction.programme();
  state["programme"] = {{"frames", programme.framesOut()},
                        {"skipped", programme.framesSkipped()},
                        {"undecodable", programme.framesUndecodable()},
                        {"fps", parts_.room.output.programme_fps},
                        {"reframe", parts_.room.output.reframe},
                        {"latency_ms_p50", programme.latencyMsPercentile(50)},
                        {"latency_ms_p99", programme.latencyMsPercentile(99)}};
  state["ingest"] = {
      {"bytes_in", counters_.ingress_bytes},   {"bytes_per_s", ingressBytesPerS()},
      {"rejected", counters_.rejected_values}, {"protocol_errors", counters_.protocol_errors},
      {"hints_sent", counters_.hints_sent},    {"peers", parts_.peers.size()},
      {"flood_closed", counters_.flood_closed}};
  addPeers(state, now);
  return state;
}

}  // namespace roomcast::editor

#include "roomcast/editor/model_learner.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

int viewRank(const std::string& v) {
  return v == "front" ? 0 : v == "side" ? 1 : v == "back" ? 2 : 3;
}

bool finite(double v) {
  return std::isfinite(v);
}

// A unit vector in the floor plane (x, y), or nullopt for a zero one.
std::optional<cv::Vec2d> horizontal(const cv::Vec3d& v) {
  const double n = std::hypot(v[0], v[1]);
  if (!(n > 1e-9) || !finite(n)) return std::nullopt;
  return cv::Vec2d(v[0] / n, v[1] / n);
}

}  // namespace

ModelLearner::ModelLearner(LearningSection params, std::vector<v1::TargetModel> enrolled)
    : params_(params), enrolled_(std::move(enrolled)) {}

void ModelLearner::reset(std::vector<v1::TargetModel> enrolled) {
  enrolled_ = std::move(enrolled);
  cameras_.clear();
}

const v1::TargetModel* ModelLearner::enrolled(const std::string& view) const {
  for (const auto& m : enrolled_)
    if (m.view() == view) return &m;
  return nullptr;
}

std::optional<v1::ModelSample> ModelLearner::refuse(Camera& c, const char* reason) {
  ++c.refused[reason];
  return std::nullopt;
}

std::uint64_t ModelLearner::refused(const std::string& reason) const {
  std::uint64_t n = 0;
  for (const auto& [id, c] : cameras_) {
    const auto it = c.refused.find(reason);
    if (it != c.refused.end()) n += it->second;
  }
  return n;
}

std::string ModelLearner::viewFor(const Moment& m) const {
  const auto to_camera = horizontal(m.centre_m - m.head_m);
  if (!to_camera) return "";
  std::optional<cv::Vec2d> facing;
  if (std::hypot(m.velocity_m_s[0], m.velocity_m_s[1]) >= params_.walking_speed_m_s)
    facing = horizontal(m.velocity_m_s);
  if (!facing) {
    const ViewCue* best = nullptr;
    for (const auto& cue : m.agreeing)
      if ((cue.best_view == "front" || cue.best_view == "back") &&
          (!best || cue.front_rho > best->front_rho))
        best = &cue;
    if (best) {
      facing = horizontal(best->centre_m - m.head_m);
      if (facing && best->best_view == "back") *facing = -*facing;
    }
  }
  if (!facing) return "";
  const double c = std::clamp(facing->dot(*to_camera), -1.0, 1.0);
  const double deg = std::acos(c) * 180.0 / CV_PI;
  return deg < 50 ? "front" : deg <= 130 ? "side" : "back";
}

std::optional<v1::ModelSample> ModelLearner::propose(const Moment& m, const Consensus& consensus) {
  if (!params_.enabled || enrolled_.empty() || !m.report) return std::nullopt;
  Camera& c = cameras_[m.camera];
  if (m.now_us < c.next_us) return std::nullopt;  // the rate, not a refusal
  if (!consensus.valid || consensus.agreeing.empty()) return refuse(c, "no consensus");
  const bool others = std::any_of(consensus.agreeing.begin(), consensus.agreeing.end(),
                                  [&](const std::string& a) { return a != m.camera; });
  if (!others || (consensus.agreeing.size() < 2 && !consensus.continues_track))
    return refuse(c, "one camera");
  if (m.agreement == Agreement::Unconfirmed) return refuse(c, "unconfirmed");
  if (!m.head) return refuse(c, "no projection");
  // A confirmed camera's own estimate is on the head more exactly than the projection
  // (calibrations are off by tens of pixels); any other camera learns at the projection.
  HeadInImage h = *m.head;
  const auto& est = m.report->estimate();
  if (m.agreement == Agreement::Confirmed && m.report->status() == v1::TRACK_STATUS_TRACKING &&
      est.hx_px() > 0 && est.hy_px() > 0) {
    h.x_px = est.x_px();
    h.y_px = est.y_px();
    h.hx_px = est.hx_px();
    h.hy_px = est.hy_px();
  }
  if (!finite(h.x_px) || !finite(h.y_px) || !(h.hx_px >= 1) || !(h.hy_px >= 1) ||
      h.x_px - h.hx_px < 0 || h.y_px - h.hy_px < 0 || h.x_px + h.hx_px > m.image.width - 1 ||
      h.y_px + h.hy_px > m.image.height - 1)
    return refuse(c, "outside the image");
  const double reach = params_.occluder_head_widths * 2.0 * std::max(h.hx_px, h.hy_px);
  for (const auto& o : m.other_heads_px)
    if (std::hypot(o.x - h.x_px, o.y - h.y_px) < reach) return refuse(c, "occluder");
  const std::string view = viewFor(m);
  if (view.empty()) return refuse(c, "facing unknown");
  if (c.views[view].learnt) return std::nullopt;  // done; re-enrolment starts over
  c.next_us = m.now_us + static_cast<std::int64_t>(1e6 / params_.sample_hz);
  v1::ModelSample s;
  s.set_camera_id(m.camera);
  s.set_seq(m.report->seq());
  s.set_x_px(static_cast<float>(h.x_px));
  s.set_y_px(static_cast<float>(h.y_px));
  s.set_hx_px(static_cast<float>(h.hx_px));
  s.set_hy_px(static_cast<float>(h.hy_px));
  s.set_vx_px(static_cast<float>(std::clamp(h.vx_px, -1000.0, 1000.0)));
  s.set_vy_px(static_cast<float>(std::clamp(h.vy_px, -1000.0, 1000.0)));
  s.set_view(view);
  s.set_id(next_id_++);
  c.pending[s.id()] = view;
  while (c.pending.size() > 16) c.pending.erase(c.pending.begin());
  ++c.asked;
  ++asked_;
  return s;
}

std::optional<v1::TargetModel> ModelLearner::onResult(const std::string& camera,
                                                      const v1::ModelSampleResult& r,
                                                      std::int64_t now_us, std::string& log) {
  log.clear();
  auto cit = cameras_.find(camera);
  if (cit == cameras_.end()) return std::nullopt;
  Camera& c = cit->second;
  const auto pit = c.pending.find(r.id());
  if (pit == c.pending.end()) {
    ++c.refused["unasked"];
    return std::nullopt;
  }
  const std::string view = pit->second;
  c.pending.erase(pit);
  ++c.answered;
  if (!r.refused().empty()) {
    ++c.refused["worker refused"];
    return std::nullopt;
  }
  if (!(r.person_evidence() >= params_.min_evidence)) {
    ++c.refused["no person evidence"];
    return std::nullopt;
  }
  const v1::TargetModel& m = r.model();
  const v1::TargetModel* ref = enrolled(view);
  if (!ref) ref = &enrolled_.front();
  double total = 0;
  bool ok = m.view() == view && m.histogram_size() == ref->histogram_size() &&
            m.bins_c0() == ref->bins_c0() && m.bins_c1() == ref->bins_c1() &&
            m.bins_c2() == ref->bins_c2() && m.color_space() == ref->color_space();
  for (int i = 0; ok && i < m.histogram_size(); ++i) {
    const double v = m.histogram(i);
    ok = finite(v) && v >= 0;
    total += v;
  }
  if (!ok || !(total > 0.5 && total < 1.5)) {
    ++c.refused["bad histogram"];
    return std::nullopt;
  }
  View& v = c.views[view];
  if (v.learnt) return std::nullopt;
  if (v.sum.empty()) {
    v.sum.assign(static_cast<std::size_t>(m.histogram_size()), 0.0);
    v.first_us = now_us;
  }
  for (int i = 0; i < m.histogram_size(); ++i) v.sum[static_cast<std::size_t>(i)] += m.histogram(i);
  v.hx += m.hx_px();
  v.hy += m.hy_px();
  ++v.frames;
  v.last_us = now_us;
  if (v.frames < params_.min_frames ||
      static_cast<double>(v.last_us - v.first_us) * 1e-6 < params_.min_span_s)
    return std::nullopt;
  v1::TargetModel learnt = m;
  learnt.clear_histogram();
  learnt.clear_grey_template();
  double sum = 0;
  for (double x : v.sum) sum += x;
  for (double x : v.sum) learnt.add_histogram(static_cast<float>(x / sum));
  learnt.set_hx_px(static_cast<float>(v.hx / v.frames));
  learnt.set_hy_px(static_cast<float>(v.hy / v.frames));
  v.learnt = true;
  v.learnt_frames = v.frames;
  v.sum.clear();
  c.learnt[view] = learnt;
  log = fmt::format("learnt its own {} model from {} frames over {:.1f} s", view, v.frames,
                    static_cast<double>(v.last_us - v.first_us) * 1e-6);
  return learnt;
}

void ModelLearner::setLearnt(const std::string& camera,
                             const std::vector<v1::TargetModel>& models) {
  Camera& c = cameras_[camera];
  for (const auto& m : models) {
    c.learnt[m.view()] = m;
    c.views[m.view()].learnt = true;
  }
}

std::vector<v1::TargetModel> ModelLearner::learnt(const std::string& camera) const {
  const auto it = cameras_.find(camera);
  std::vector<v1::TargetModel> out;
  if (it == cameras_.end()) return out;
  for (const auto& [view, m] : it->second.learnt) out.push_back(m);
  return mergeModels({}, out);
}

std::vector<v1::TargetModel> mergeModels(std::vector<v1::TargetModel> base,
                                         const std::vector<v1::TargetModel>& learnt) {
  if (learnt.empty()) return base;
  std::vector<v1::TargetModel> out;
  for (const auto& m : learnt) {
    auto same =
        std::find_if(out.begin(), out.end(), [&](const auto& e) { return e.view() == m.view(); });
    if (same != out.end())
      *same = m;
    else
      out.push_back(m);
  }
  const bool front =
      std::any_of(out.begin(), out.end(), [](const auto& m) { return m.view() == "front"; });
  for (const auto& m : base)
    if (!front && m.view() == "front") out.push_back(m);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return viewRank(a.view()) < viewRank(b.view());
  });
  return out;
}

nlohmann::json ModelLearner::stateJson(const std::string& camera) const {
  nlohmann::json j = {{"enabled", params_.enabled}};
  const auto it = cameras_.find(camera);
  nlohmann::json views = nlohmann::json::object(), refused = nlohmann::json::object();
  nlohmann::json learnt = nlohmann::json::array();
  std::uint64_t asked = 0, answered = 0;
  if (it != cameras_.end()) {
    for (const auto& [name, v] : it->second.views) {
      views[name] = {{"frames", v.learnt ? v.learnt_frames : v.frames}, {"learnt", v.learnt}};
      if (v.learnt) learnt.push_back(name);
    }
    for (const auto& [why, n] : it->second.refused) refused[why] = n;
    asked = it->second.asked;
    answered = it->second.answered;
  }
  j["learnt"] = learnt;
  j["views"] = views;
  j["samples_asked"] = asked;
  j["samples_answered"] = answered;
  j["refused"] = refused;
  return j;
}

}  // namespace roomcast::editor

#include "roomcast/editor/worker_ingest.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "roomcast/common/framing.hpp"
#include "roomcast/common/log.hpp"
#include "roomcast/common/tracker_params.hpp"

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

// A calibration's extrinsics that no camera of this room can have (a translation in mm read as
// m, a rotation of another camera, a world frame of another room): "" when plausible, else why
// not. With a bounded floor area: the camera centre within 10 m of it horizontally and between
// -1 and 15 m high, and the floor area's centre at head height in front of the camera; without
// one (a real room without epipolar.floor_area_m), the centre within 100 m of the origin.
std::string absurdExtrinsics(const CameraModel& m, const cv::Vec4d& floor, const cv::Vec2d& head) {
  const cv::Vec3d c = m.centre();
  if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
    return "its camera centre is not finite";
  const bool bounded = floor[2] - floor[0] < 1e6 && floor[3] - floor[1] < 1e6;
  if (!bounded) {
    if (cv::norm(c) > 100.0)
      return fmt::format("its camera centre ({:.1f}, {:.1f}, {:.1f}) m is {:.0f} m from the origin",
                         c[0], c[1], c[2], cv::norm(c));
    return "";
  }
  const double dx = std::max({0.0, floor[0] - c[0], c[0] - floor[2]});
  const double dy = std::max({0.0, floor[1] - c[1], c[1] - floor[3]});
  if (std::hypot(dx, dy) > 10.0 || c[2] < -1.0 || c[2] > 15.0)
    return fmt::format(
        "its camera centre ({:.1f}, {:.1f}, {:.1f}) m is far outside the room (floor x "
        "{:.1f}..{:.1f} "
        "y {:.1f}..{:.1f} m)",
        c[0], c[1], c[2], floor[0], floor[2], floor[1], floor[3]);
  const cv::Vec3d middle(0.5 * (floor[0] + floor[2]), 0.5 * (floor[1] + floor[3]),
                         0.5 * (head[0] + head[1]));
  if ((m.R * middle + m.t)[2] <= 0) return "it looks away from the room (its middle is behind it)";
  return "";
}

}  // namespace

WorkerIngest::WorkerIngest(const RoomConfig& room, std::vector<v1::TargetModel> models,
                           CameraRegistry& registry, PeerTable& peers, Direction& direction,
                           const EditorOutputs& outputs)
    : room_(room),
      models_(std::move(models)),
      registry_(registry),
      peers_(peers),
      direction_(direction),
      outputs_(outputs),
      learner_(room.learning, models_) {
  for (const auto& c : room_.cameras) {
    CameraModel m = cameraModel(room_, c);  // throws naming the calibration file
    m.id = c.id;
    calibration_yaml_[c.id] = cameraToYaml(m);
    calibration_[c.id] = std::move(m);
  }
}

void WorkerIngest::fitCalibration(const Peer& peer, const v1::WorkerHello& hello) {
  const std::string& id = hello.camera_id();
  const CameraModel& room_model = calibration_.at(id);
  const CameraSection* section = room_.camera(id);
  const std::string origin = section && !section->calibration.empty()
                                 ? section->calibration
                                 : "the synthetic pose in " + room_.file;
  const std::string frames =
      fmt::format("the frames of worker {} ({})", peer.address,
                  hello.source_uri().empty() ? "no source named" : hello.source_uri());
  const cv::Size size(static_cast<int>(hello.width_px()), static_cast<int>(hello.height_px()));
  if (const std::string why =
          absurdExtrinsics(room_model, floorArea(room_), room_.epipolar.head_height_m);
      !why.empty()) {
    const std::string message =
        fmt::format("camera {}: calibration {} refused: {}", id, origin, why);
    peers_.rejectValue(peer, "calibration", message);
    spdlog::error("{}; {} tracks without epipolar geometry until the calibration is fixed", message,
                  id);
    calibration_yaml_[id].clear();
    direction_.setCalibration(id, nullptr);
    return;
  }
  if (size.width <= 0 || size.height <= 0 || size == room_model.image_size) {
    calibration_yaml_[id] = cameraToYaml(room_model);
    direction_.setCalibration(id, &room_model);
    return;
  }
  const CalibrationFit fit = fitCalibrationToFrame(room_model, size, origin, frames);
  if (fit.ok) {
    spdlog::info("{}", fit.message);
    calibration_yaml_[id] = cameraToYaml(fit.camera);
    direction_.setCalibration(id, &fit.camera);
    return;
  }
  peers_.rejectValue(peer, "calibration", fit.message);
  spdlog::error("{}; {} tracks without epipolar geometry until a worker delivers {}x{}",
                fit.message, id, room_model.image_size.width, room_model.image_size.height);
  calibration_yaml_[id].clear();  // the worker gets no calibration that does not fit
  direction_.setCalibration(id, nullptr);
}

v1::WorkerConfig WorkerIngest::workerConfig(const std::string& camera_id) const {
  v1::WorkerConfig cfg;
  cfg.set_camera_id(camera_id);
  cfg.set_calibration_yaml(calibration_yaml_.at(camera_id));
  *cfg.mutable_tracker() = trackerParams(room_.tracker);
  for (const auto& m : modelsOf(camera_id)) *cfg.add_models() = m;
  cfg.set_thumbnail_width_px(static_cast<std::uint32_t>(room_.output.thumbnail_width_px));
  cfg.set_thumbnail_fps(static_cast<float>(room_.output.thumbnail_fps));
  cfg.set_jpeg_quality(static_cast<std::uint32_t>(room_.output.jpeg_quality));
  cfg.set_report_hypotheses(5);
  auto* g = cfg.mutable_geometry();
  g->set_head_height_min_m(static_cast<float>(room_.epipolar.head_height_m[0]));
  g->set_head_height_max_m(static_cast<float>(room_.epipolar.head_height_m[1]));
  g->set_head_radius_min_m(static_cast<float>(room_.epipolar.head_radius_m[0]));
  g->set_head_radius_max_m(static_cast<float>(room_.epipolar.head_radius_m[1]));
  const cv::Vec4d floor = floorArea(room_);
  g->set_floor_x_min_m(static_cast<float>(floor[0]));
  g->set_floor_y_min_m(static_cast<float>(floor[1]));
  g->set_floor_x_max_m(static_cast<float>(floor[2]));
  g->set_floor_y_max_m(static_cast<float>(floor[3]));
  return cfg;
}

const std::vector<v1::TargetModel>& WorkerIngest::modelsOf(const std::string& camera) const {
  const auto own = camera_target_models_.find(camera);
  return own != camera_target_models_.end() ? own->second : models_;
}

void WorkerIngest::setLearntModels(
    const std::map<std::string, std::vector<v1::TargetModel>>& learnt) {
  for (const auto& [camera, models] : learnt) {
    if (!registry_.known(camera) || models.empty()) continue;
    learner_.setLearnt(camera, models);
    camera_target_models_[camera] = mergeModels(models_, learner_.learnt(camera));
  }
}

void WorkerIngest::learnFrom(Peer& peer, const v1::TrackReport& report, EditorTime now) {
  if (!room_.learning.enabled) return;
  const EpipolarCoordinator& coord = direction_.coordinator();
  const Consensus& c = coord.consensus();
  const CameraModel* cam = coord.camera(peer.camera_id);
  if (!cam || !c.valid) return;
  const CameraEntry* e = registry_.entry(peer.camera_id);
  ModelLearner::Moment m;
  m.camera = peer.camera_id;
  m.report = &report;
  m.image = cv::Size(static_cast<int>(report.width_px()), static_cast<int>(report.height_px()));
  if (m.image.width <= 0 || m.image.height <= 0) m.image = cam->image_size;
  m.centre_m = cam->centre();
  m.agreement = coord.agreement(peer.camera_id, now.wall_us);
  const double fps = e && e->hello && e->hello->fps() > 0 ? e->hello->fps() : 30.0;
  m.head = coord.headIn(peer.camera_id, 1.0 / fps);
  for (const auto& o : c.other_heads_m)
    if (auto p = coord.project(peer.camera_id, o)) m.other_heads_px.push_back(*p);
  m.head_m = c.head_m;
  m.velocity_m_s = coord.track().velocity();
  for (const auto& id : c.agreeing) {
    if (id == peer.camera_id) continue;
    const CameraModel* other = coord.camera(id);
    const CameraEntry* oe = registry_.entry(id);
    if (!other || !oe || !oe->latest()) continue;
    m.agreeing.push_back({other->centre(), oe->latest()->best_view(), frontRho(*oe->latest())});
  }
  m.now_us = now.wall_us;
  auto sample = learner_.propose(m, c);
  if (!sample) return;
  v1::Envelope env;
  *env.mutable_model_sample() = std::move(*sample);
  peer.link.send(env, true);
}

void WorkerIngest::onModelSampleResult(Peer& peer, const v1::ModelSampleResult& result,
                                       EditorTime now) {
  if (!result.camera_id().empty() && result.camera_id() != peer.camera_id)
    return peers_.rejectValue(peer, "model sample",
                              "for another camera '" + result.camera_id() + "'");
  if (enrolment_.id != 0 && result.id() == enrolment_.id) return finishEnrolment(peer, result);
  std::string log;
  auto model = learner_.onResult(peer.camera_id, result, now.wall_us, log);
  if (!model) return;
  std::vector<v1::TargetModel>& own = camera_target_models_[peer.camera_id];
  own = mergeModels(models_, learner_.learnt(peer.camera_id));
  v1::Envelope env;
  *env.mutable_worker_config() = workerConfig(peer.camera_id);
  peer.link.send(env, false);
  spdlog::info("Camera {} {}: its worker now tracks with {} models{}", peer.camera_id, log,
               own.size(), outputs_.learnt_models ? "; saving them" : "");
  if (outputs_.learnt_models)
    outputs_.learnt_models(peer.camera_id, learner_.learnt(peer.camera_id));
}

std::string WorkerIngest::enrolAt(const std::string& camera, double fx, double fy,
                                  const std::string& who, EditorTime /*now*/, int& code) {
  code = 400;
  if (!registry_.known(camera)) {
    code = 404;
    return fmt::format("no camera '{}' in this room", printable(camera));
  }
  if (!(fx >= 0 && fx <= 1 && fy >= 0 && fy <= 1))
    return fmt::format(
        "the click ({}, {}) is outside the image (fractions of its width and "
        "height, 0 to 1)",
        fx, fy);
  const CameraEntry* e = registry_.entry(camera);
  const v1::TrackReport* r = e ? e->latest() : nullptr;
  Peer* peer = peers_.openWorker(camera);
  if (!peer || !r || r->width_px() == 0 || r->height_px() == 0) {
    code = 409;
    return fmt::format("camera {} is offline or has reported no frame yet", camera);
  }
  // The head's size: the enrolled one when there is one (the same lecturer, about the same
  // distance), else 3 % of the image's width.
  double hx = 0.03 * r->width_px(), hy = 1.25 * hx;
  for (const auto& m : modelsOf(camera))
    if (m.hx_px() > 0 && m.hy_px() > 0) {
      hx = m.hx_px();
      hy = m.hy_px();
      break;
    }
  const double x = fx * (r->width_px() - 1), y = fy * (r->height_px() - 1);
  if (x - hx < 0 || y - hy < 0 || x + hx > r->width_px() - 1 || y + hy > r->height_px() - 1)
    return fmt::format(
        "the head at {:.0f},{:.0f} ({:.0f}x{:.0f} px) reaches past the edge of {}'s {}x{} image", x,
        y, hx, hy, camera, r->width_px(), r->height_px());
  v1::ModelSample s;
  s.set_camera_id(camera);
  s.set_seq(r->seq());
  s.set_x_px(static_cast<float>(x));
  s.set_y_px(static_cast<float>(y));
  s.set_hx_px(static_cast<float>(hx));
  s.set_hy_px(static_cast<float>(hy));
  s.set_view("front");
  s.set_id(next_enrol_id_++);
  v1::Envelope env;
  *env.mutable_model_sample() = s;
  if (!peer->link.send(env, false)) {
    code = 409;
    return fmt::format("camera {}'s worker connection refused the request", camera);
  }
  enrolment_ = {s.id(), camera, who, "waiting for the worker", x, y, false};
  code = 200;
  spdlog::info(
      "Enrolment by {}: today's lecturer is the head at {:.0f},{:.0f} of {}; asked its "
      "worker for the model",
      who, x, y, camera);
  return "";
}

void WorkerIngest::finishEnrolment(Peer& peer, const v1::ModelSampleResult& result) {
  enrolment_.id = 0;
  if (!result.refused().empty() || !result.has_model()) {
    enrolment_.outcome = "the worker took no model: " + printable(result.refused(), 200);
    spdlog::error("Enrolment by {} on {} failed: {}; the models stay as they were", enrolment_.who,
                  peer.camera_id, enrolment_.outcome);
    return;
  }
  v1::TargetModel front = result.model();
  front.set_view("front");
  models_ = {front};
  learner_.reset(models_);
  camera_target_models_.clear();
  for (const auto& id : registry_.ids()) {
    Peer* p = peers_.openWorker(id);
    if (!p) continue;
    v1::Envelope env;
    *env.mutable_worker_config() = workerConfig(id);
    p->link.send(env, false);
  }
  enrolment_.ok = true;
  enrolment_.outcome = fmt::format(
      "enrolled from {}'s frame {} (person evidence {:.2f}); every camera learns its own "
      "models again",
      peer.camera_id, result.seq(), result.person_evidence());
  spdlog::info("Enrolment by {}: {}; new models sent to every worker{}", enrolment_.who,
               enrolment_.outcome, outputs_.enrolled ? ", saving them" : "");
  if (outputs_.enrolled) outputs_.enrolled(models_);
}

nlohmann::json WorkerIngest::enrolmentJson() const {
  if (enrolment_.camera.empty()) return nlohmann::json::object();
  return {{"camera", enrolment_.camera},         {"by", enrolment_.who},
          {"x_px", std::round(enrolment_.x_px)}, {"y_px", std::round(enrolment_.y_px)},
          {"pending", enrolment_.id != 0},       {"ok", enrolment_.ok},
          {"outcome", enrolment_.outcome}};
}

void WorkerIngest::setCameraTargetModels(
    std::map<std::string, std::vector<v1::TargetModel>> per_camera) {
  // A camera's own models (enrolled in it) are what learning would give it: nothing to learn.
  for (const auto& [camera, models] : per_camera) learner_.setLearnt(camera, models);
  camera_target_models_ = std::move(per_camera);
}

void WorkerIngest::onHello(PeerId id, Peer& peer, const v1::WorkerHello& hello, EditorTime now) {
  // The protocol version was checked with the hello (PeerAuthenticator::admitWorkerHello).
  // Without a room secret this hello is the first message: the peer is told no camera id
  // and no path, the log has them.
  if (!registry_.known(hello.camera_id()))
    return peers_.protocolError(
        id, peer, v1::Error::ERROR_UNKNOWN_CAMERA,
        "worker refused: its camera is not in the editor's room file (the editor's log names it)",
        fmt::format("camera '{}' is not in the room file {}", hello.camera_id(), room_.file));
  if (auto err = registry_.connect(hello, now.wall_us); !err.empty())
    return peers_.protocolError(id, peer, v1::Error::ERROR_BAD_VALUE, "worker refused: " + err);
  peer.role = PeerRole::Worker;
  peer.camera_id = hello.camera_id();
  peers_.bindWorker(peer.camera_id, id);
  fitCalibration(peer, hello);
  v1::Envelope env;
  *env.mutable_worker_config() = workerConfig(peer.camera_id);
  peer.link.send(env, false);
  spdlog::info("Worker for {} connected from {} ({}x{} at {:.0f} fps, {}{}): config sent",
               peer.camera_id, peer.address, hello.width_px(), hello.height_px(), hello.fps(),
               printable(hello.source_uri()), hello.jpeg_passthrough() ? ", JPEG passthrough" : "");
  if (models_.empty() && !warned_no_models_) {
    warned_no_models_ = true;
    spdlog::warn(
        "No target models (tracker.models is not set): workers cannot track; enrol the "
        "person with roomcast-enroll and name the file in the room file");
  }
  direction_.onWorkerJoined(now);
}

void WorkerIngest::onReport(Peer& peer, const v1::TrackReport& report, EditorTime now) {
  if (!report.camera_id().empty() && report.camera_id() != peer.camera_id)
    return peers_.rejectValue(peer, "report", "for another camera '" + report.camera_id() + "'");
  const CameraEntry* e = registry_.entry(peer.camera_id);
  const auto old_status = e && e->latest() ? e->latest()->status() : v1::TRACK_STATUS_UNSPECIFIED;
  if (auto err = registry_.addReport(peer.camera_id, report, now.wall_us); !err.empty())
    return peers_.rejectValue(peer, "report", err);
  if (outputs_.report) outputs_.report(*registry_.entry(peer.camera_id)->latest());
  if (report.status() != old_status)
    spdlog::debug("Camera {} is {} (front rho {:.3f})", peer.camera_id,
                  trackStatusName(report.status()), frontRho(report));
  direction_.onReport(report, now);
  learnFrom(peer, report, now);
}

void WorkerIngest::onFrame(Peer& peer, const v1::Frame& frame, EditorTime now) {
  if (!frame.camera_id().empty() && frame.camera_id() != peer.camera_id)
    return peers_.rejectValue(peer, "frame", "for another camera '" + frame.camera_id() + "'");
  if (auto err = registry_.addFrame(peer.camera_id, frame, now.wall_us); !err.empty())
    return peers_.rejectValue(peer, "frame", err);
  const CameraEntry* e = registry_.entry(peer.camera_id);
  if (frame.kind() == v1::FRAME_KIND_HEAD_CROP) return direction_.onHeadCrop(peer.camera_id, frame);
  if (frame.kind() == v1::FRAME_KIND_THUMBNAIL) {
    if (outputs_.camera_thumbnail) outputs_.camera_thumbnail(peer.camera_id, *e->thumbnail);
    return;
  }
  if (outputs_.camera_full) outputs_.camera_full(peer.camera_id, *e->full);
  direction_.onFullFrame(peer.camera_id, frame.seq(), now);
}

void WorkerIngest::onStatus(Peer& peer, const v1::CameraStatus& st) {
  if (!st.camera_id().empty() && st.camera_id() != peer.camera_id)
    return peers_.rejectValue(peer, "camera status", "for another camera '" + st.camera_id() + "'");
  const auto* before = registry_.entry(peer.camera_id);
  const auto old_state = before && before->worker_status ? before->worker_status->state()
                                                         : v1::SOURCE_STATE_UNSPECIFIED;
  if (auto err = registry_.addStatus(peer.camera_id, st); !err.empty())
    return peers_.rejectValue(peer, "camera status", err);
  if (st.state() != old_state)
    spdlog::info("Camera {} source is {}{}", peer.camera_id,
                 v1::SourceState_Name(st.state()).substr(13),
                 st.reason().empty() ? "" : ": " + st.reason());
}

void WorkerIngest::onClose(const Peer& peer, const std::string& reason, EditorTime now) {
  registry_.disconnect(peer.camera_id, reason);
  spdlog::warn("Worker for {} disconnected ({}): camera offline until it reconnects",
               peer.camera_id, reason);
  direction_.onWorkerLeft(peer.camera_id, now);
}

}  // namespace roomcast::editor

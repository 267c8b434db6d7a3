#include "roomcast/editor/direction.hpp"

#include <algorithm>
#include <vector>

#include <fmt/format.h>
#include <spdlog/fmt/ranges.h>
#include <spdlog/spdlog.h>

namespace roomcast::editor {

namespace v1 = roomcast::v1;

namespace {

constexpr std::int64_t kHandoverMaxAgeUs = 500'000;  // an older full frame is not "feeding"

DirectorParams directorParams(const RoomConfig& room) {
  DirectorParams p;
  p.min_shot_s = room.director.min_shot_s;
  p.switch_margin = room.director.switch_margin;
  p.switch_hold_s = room.director.switch_hold_s;
  p.lost_grace_s = room.director.lost_grace_s;
  p.degraded_hold_s = room.director.degraded_hold_s;
  p.wide_camera = room.director.wide_camera;
  // Pose-aware scoring only with a head pose (headpose.enabled) to score with.
  p.face_angle_weight = room.headpose.enabled ? room.director.face_angle_weight : 0.0;
  if (p.wide_camera.empty())
    for (const auto& c : room.cameras)
      if (c.wide) {
        p.wide_camera = c.id;
        break;
      }
  return p;
}

EpipolarParams epipolarParams(const RoomConfig& room) {
  EpipolarParams p;
  p.enabled = room.epipolar.enabled;
  p.hint_rate_hz = room.epipolar.hint_rate_hz;
  p.line_sigma_px = room.epipolar.line_sigma_px;
  p.hint_fraction = room.epipolar.hint_fraction;
  p.disagreement_sigmas = room.epipolar.disagreement_sigmas;
  p.disagreement_fraction = room.epipolar.disagreement_fraction;
  p.head_height_m = room.epipolar.head_height_m;
  p.head_radius_m = room.epipolar.head_radius_m;
  p.calibration_error_px = room.epipolar.calibration_error_px;
  p.floor_area_m = floorArea(room);
  return p;
}

std::vector<std::string> cameraIds(const RoomConfig& room) {
  std::vector<std::string> ids;
  for (const auto& c : room.cameras) ids.push_back(c.id);
  return ids;
}

// Every camera of the room, calibrated (throws naming the calibration file).
std::vector<CameraModel> cameraModels(const RoomConfig& room) {
  std::vector<CameraModel> models;
  for (const auto& c : room.cameras) {
    CameraModel m = cameraModel(room, c);
    m.id = c.id;
    models.push_back(std::move(m));
  }
  return models;
}

std::unique_ptr<HeadPoseService> makeHeadPoseService(const RoomConfig& room) {
  HeadPoseServiceParams hp;
  hp.pair_window_ms = room.epipolar.pair_window_ms;
  hp.max_speed_m_s = room.headpose.max_speed_m_s;
  hp.reacquire_after_s = room.headpose.reacquire_after_s;
  hp.colour_centre_in_head_m = room.headpose.colour_centre_in_head_m;
  hp.max_image_pixels = room.editor.max_image_pixels;
  hp.room_min_m = {-1.0, -1.0, -0.5};
  hp.room_max_m = {room.scene.room_size_m[0] + 1.0, room.scene.room_size_m[1] + 1.0,
                   room.scene.room_size_m[2] + 0.5};
  std::vector<CameraModel> models = cameraModels(room);
  // By id, as the service has always been given them.
  std::sort(models.begin(), models.end(),
            [](const CameraModel& a, const CameraModel& b) { return a.id < b.id; });
  for (const auto& m : models)
    for (int k = 0; k < 3; ++k) {  // a real room may be larger than the synthetic one
      hp.room_min_m[k] = std::min(hp.room_min_m[k], m.centre()[k] - 1.0);
      hp.room_max_m[k] = std::max(hp.room_max_m[k], m.centre()[k] + 1.0);
    }
  return std::make_unique<HeadPoseService>(std::move(models), hp);
}

}  // namespace

Direction::Direction(const RoomConfig& room, CameraRegistry& registry, PeerTable& peers,
                     const EditorOutputs& outputs, EditorCounters& counters)
    : room_(room),
      registry_(registry),
      peers_(peers),
      outputs_(outputs),
      counters_(counters),
      director_(directorParams(room), cameraIds(room)),
      coordinator_(epipolarParams(room), cameraModels(room)),
      // Reframed frames leave from the programme's reframe thread (outputs_.programme and the
      // hub are safe there); passthrough frames from onFullFrame, on the io thread.
      programme_(room.output, room.editor.max_image_pixels,
                 [this](const ProgrammeFrame& f, std::int64_t offered_us) {
                   return outputs_.programme ? outputs_.programme(f) : offered_us;
                 }) {
  if (room_.headpose.enabled) {
    head_pose_ = makeHeadPoseService(room_);
    head_pose_->start();
    spdlog::info(
        "Head pose on: head crops from the two best tracking cameras, {} per s; "
        "director face_angle_weight {:.2f}",
        room_.headpose.crop_fps, director_.params().face_angle_weight);
  }
}

Direction::~Direction() {
  if (head_pose_) head_pose_->stop();
}

void Direction::setCalibration(const std::string& camera, const CameraModel* model) {
  if (model)
    coordinator_.setCamera(*model);
  else
    coordinator_.removeCamera(camera);
}

void Direction::direct(EditorTime now) {
  std::vector<CameraView> views;
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    CameraView v;
    v.camera_id = id;
    const CameraState state = registry_.health(id, now.wall_us).state;
    v.online = state != CameraState::Offline;
    v.degraded = state == CameraState::Degraded;
    if (const auto* r = e->latest()) {
      v.tracking = r->status() == v1::TRACK_STATUS_TRACKING;
      v.rho_front = frontRho(*r);
    }
    v.unconfirmed = coordinator_.agreement(id, now.wall_us) == Agreement::Unconfirmed;
    views.push_back(std::move(v));
  }
  director_clock_us_ = std::max(director_clock_us_, now.wall_us);
  if (head_pose_) {
    applyHeadPose(now.wall_us);
    chooseHeadPosePair();
  }
  if (auto cut = director_.update(director_clock_us_, views)) {
    if (mode_ == OperatorMode::Automatic)
      commitCut(std::move(*cut), now);
    else
      spdlog::info("Automatic would cut {} -> {} ({}); the operator holds {} on air ({})",
                   cut->from.empty() ? "(none)" : cut->from, cut->to, cut->reason, on_air_,
                   toString(mode_));
  }
  holdOperatorShot(now);
}

Cut Direction::cutTo(const std::string& to, std::string reason, std::string detail) const {
  Cut cut;
  cut.time_us = director_clock_us_;
  cut.to = to;
  cut.reason = std::move(reason);
  cut.detail = std::move(detail);
  return cut;
}

void Direction::commitCut(Cut cut, EditorTime now, bool quiet) {
  // The director's cut starts from its own shot; the programme's from what is on air.
  cut.from = on_air_;
  auto rho = [this](const std::string& id) {
    const CameraEntry* e = registry_.entry(id);
    return e && e->latest() ? frontRho(*e->latest()) : 0.0;
  };
  cut.rho_from = rho(cut.from);
  cut.rho_to = rho(cut.to);
  if (!quiet)
    spdlog::info("Cut {} -> {}: {}", cut.from.empty() ? "(none)" : cut.from, cut.to, cut.reason);
  on_air_ = cut.to;
  shot_start_us_ = cut.time_us;
  // Make before break: the old camera keeps feeding the programme until the new one's first
  // full frame arrives, but only if it is feeding it now (connected, a recent full frame).
  const CameraEntry* feeding = registry_.entry(programme_camera_);
  if (!feeding || !feeding->connected || !feeding->full ||
      now.wall_us - feeding->full->received_us > kHandoverMaxAgeUs)
    programme_camera_ = cut.to;
  cuts_.push_back(cut);
  if (outputs_.cut) outputs_.cut(cuts_.back());
  updateStreamControl();
}

bool Direction::online(const std::string& camera, std::int64_t now_us) const {
  return registry_.entry(camera) && registry_.health(camera, now_us).state != CameraState::Offline;
}

void Direction::holdOperatorShot(EditorTime now) {
  const std::string& wide = director_.wideCamera();
  if (mode_ == OperatorMode::Pinned && !online(pinned_, now.wall_us)) {
    // The operator chose manual: the wide shot is the neutral picture that keeps it manual.
    const std::string gone = pinned_;
    pinned_.clear();
    if (!wide.empty() && wide != gone && online(wide, now.wall_us)) {
      mode_ = OperatorMode::Wide;
      operator_note_ = fmt::format("{} (pinned) went offline: wide shot, still manual", gone);
      spdlog::warn(
          "Operator: pinned camera {} went offline; the wide camera {} goes on air "
          "(mode wide; \"auto\" gives the programme back to the director)",
          gone, wide);
      if (on_air_ != wide)
        commitCut(cutTo(wide, fmt::format("{}, pinned by the operator, went offline: the wide "
                                          "camera {} (mode wide)",
                                          gone, wide)),
                  now);
      return;
    }
    operator_note_ = fmt::format("{} (pinned) and the wide camera went offline: automatic", gone);
  } else if (mode_ == OperatorMode::Wide && !online(wide, now.wall_us)) {
    operator_note_ = fmt::format("the wide camera {} went offline: automatic", wide);
  } else {
    return;
  }
  mode_ = OperatorMode::Automatic;
  const std::string& choice = director_.onAir();
  spdlog::warn("Operator: {}; the director's choice {} goes on air", operator_note_,
               choice.empty() ? "(none yet)" : choice);
  if (!choice.empty() && choice != on_air_) {
    commitCut(cutTo(choice, operator_note_ + ": the director's choice " + choice), now);
    director_.restartShot(director_clock_us_);
  }
}

OperatorOutcome Direction::applyOperator(const OperatorCommand& command, const std::string& who,
                                         EditorTime now) {
  director_clock_us_ = std::max(director_clock_us_, now.wall_us);
  OperatorOutcome out;
  std::string target, what;
  switch (command.mode) {
    case OperatorMode::Pinned:
      if (!registry_.entry(command.camera)) {
        std::string ids;
        for (const auto& id : registry_.ids()) ids += (ids.empty() ? "" : ", ") + id;
        out.error = OperatorOutcome::Error::UnknownCamera;
        out.message = fmt::format("no camera '{}' in this room ({})", command.camera, ids);
        return out;
      }
      if (!online(command.camera, now.wall_us)) {
        out.error = OperatorOutcome::Error::Unavailable;
        out.message = fmt::format("{} is offline: it cannot go on air", command.camera);
        return out;
      }
      target = command.camera;
      what = "pin " + target;
      break;
    case OperatorMode::Wide:
      target = director_.wideCamera();
      if (target.empty() || !online(target, now.wall_us)) {
        out.error = OperatorOutcome::Error::Unavailable;
        out.message = target.empty() ? std::string("this room has no camera")
                                     : fmt::format("the wide camera {} is offline", target);
        return out;
      }
      what = "wide shot " + target;
      break;
    case OperatorMode::Automatic:
      target = director_.onAir();
      what = "automatic (the director's choice " + (target.empty() ? "(none yet)" : target) + ")";
      break;
  }
  const OperatorMode was = mode_;
  mode_ = command.mode;
  pinned_ = command.mode == OperatorMode::Pinned ? target : std::string();
  operator_by_ = who;
  operator_since_us_ = director_clock_us_;
  operator_note_.clear();
  out.cut = !target.empty() && target != on_air_;
  const std::string from = on_air_;
  if (out.cut) {
    commitCut(cutTo(target, "operator", what + " by " + who), now, /*quiet=*/true);
    // Back in automatic: the programme's new shot is the director's, min_shot_s from here.
    if (command.mode == OperatorMode::Automatic) director_.restartShot(director_clock_us_);
  }
  out.message =
      out.cut ? fmt::format("{}: cut {} -> {}", what, from.empty() ? "(none)" : from, target)
              : fmt::format("{}: {} stays on air", what, on_air_.empty() ? "nothing" : on_air_);
  spdlog::info("Operator {}: {} (mode {} -> {}; automatic would choose {})", who, out.message,
               toString(was), toString(mode_),
               director_.onAir().empty() ? "(none yet)" : director_.onAir());
  return out;
}

void Direction::onReport(const v1::TrackReport& report, EditorTime now) {
  direct(now);
  coordinate(report.capture_time_us());
}

void Direction::onWorkerJoined(EditorTime now) {
  direct(now);
  updateStreamControl();
}

void Direction::onWorkerLeft(const std::string& camera, EditorTime now) {
  if (programme_camera_ == camera) programme_camera_ = on_air_;
  direct(now);
  updateStreamControl();
}

void Direction::onFullFrame(const std::string& camera, std::uint64_t seq, EditorTime now) {
  const std::string& on_air = on_air_;
  if (camera == on_air && programme_camera_ != on_air) {
    // Make before break: the new shot's first full frame is here, the old camera may stop.
    programme_camera_ = on_air;
    updateStreamControl();
  }
  if (camera != programme_camera_) return;
  auto out =
      programme_.offer(camera, *registry_.entry(camera)->full, headFor(camera, seq), now.wall_us);
  if (!out) return;
  const std::int64_t out_us = outputs_.programme ? outputs_.programme(*out) : now.wall_us;
  programme_.noteSent(*out, out_us);
}

void Direction::onHeadCrop(const std::string& camera, const v1::Frame& frame) {
  if (!head_pose_) return;  // not asked for: counted by the registry, dropped
  HeadCrop c;
  c.camera_id = camera;
  c.seq = frame.seq();
  c.capture_time_us = frame.capture_time_us();
  c.offset_x_px = static_cast<int>(frame.offset_x_px());
  c.offset_y_px = static_cast<int>(frame.offset_y_px());
  c.full_width_px = static_cast<int>(frame.full_width_px());
  c.full_height_px = static_cast<int>(frame.full_height_px());
  c.jpeg = std::make_shared<const std::string>(frame.jpeg());
  if (const auto h = headFor(camera, frame.seq()))
    c.head_px = cv::Point2d(h->x + h->width / 2, h->y + h->height / 2);
  for (const auto& id : registry_.ids()) {
    const CameraEntry* o = registry_.entry(id);
    if (o && o->connected && o->latest() && o->latest()->status() == v1::TRACK_STATUS_TRACKING) {
      HeadCrop::View& v = c.views[id];
      v.best_view = o->latest()->best_view();
      for (const auto& sc : o->latest()->scores())
        if (sc.view() == "front") v.front_rho = sc.rho_smoothed();
    }
  }
  head_pose_->offer(std::move(c));
}

void Direction::updateStreamControl() {
  const std::string& on_air = on_air_;
  for (const auto& [cam, pid] : peers_.workers()) {
    Peer* peer = peers_.openWorker(cam);
    if (!peer) continue;
    const int viewers = outputs_.viewers ? outputs_.viewers(cam) : 0;
    const char* reason = "idle";
    bool want = false;
    if (cam == on_air) {
      want = true;
      reason = "on air";
    } else if (cam == programme_camera_) {
      want = true;
      reason = "handover";  // until the new on-air camera's first full frame arrives
    } else if (viewers > 0) {
      want = true;
      reason = "viewer";
    }
    const bool crops = head_pose_ && (cam == head_pair_[0] || cam == head_pair_[1]);
    if (peer->full_frames_sent && *peer->full_frames_sent == want && peer->head_crops_sent &&
        *peer->head_crops_sent == crops)
      continue;
    v1::Envelope env;
    auto* sc = env.mutable_stream_control();
    sc->set_full_frames(want);
    sc->set_max_fps(cam == on_air ? static_cast<float>(room_.output.programme_fps) : 0.0f);
    sc->set_reason(crops && !want ? "head pose" : reason);
    sc->set_head_crops(crops);
    if (crops) {
      sc->set_head_crop_fps(static_cast<float>(room_.headpose.crop_fps));
      sc->set_head_crop_scale(static_cast<float>(room_.headpose.crop_scale));
    }
    if (peer->link.send(env, false)) {
      peer->full_frames_sent = want;
      peer->head_crops_sent = crops;
      ++counters_.stream_controls;
      spdlog::debug("Camera {}: full frames {} ({})", cam, want ? "on" : "off", reason);
    }
  }
}

void Direction::coordinate(std::int64_t ref_us) {
  const auto window_us = static_cast<std::int64_t>(room_.epipolar.pair_window_ms * 1e3);
  std::vector<TrackObservation> moment;
  for (const auto* r : registry_.momentAt(ref_us, window_us)) {
    TrackObservation o;
    o.camera_id = r->camera_id();  // the registry fills it when a worker leaves it empty
    o.capture_time_us = r->capture_time_us();
    o.status = r->status();
    o.x_px = r->estimate().x_px();
    o.y_px = r->estimate().y_px();
    o.hx_px = r->estimate().hx_px();
    o.hy_px = r->estimate().hy_px();
    for (const auto& sc : r->scores()) o.rho = std::max(o.rho, double{sc.rho_smoothed()});
    o.person_evidence = r->person_evidence();  // -1: the worker's cue is off or unavailable
    for (const auto& h : r->hypotheses())
      o.hypotheses.push_back({h.x_px(), h.y_px(), h.hx_px(), h.hy_px(), h.weight(), h.rho()});
    moment.push_back(std::move(o));
  }
  auto hints = coordinator_.update(ref_us, moment);
  const Consensus& c = coordinator_.consensus();
  for (const auto& [cam, a] : c.cameras) {
    auto& logged = agreement_logged_[cam];
    if (a == logged || (a == Agreement::Unknown && !c.valid)) continue;
    if (a == Agreement::Unconfirmed)
      spdlog::info(
          "Camera {}: unconfirmed: it tracks {:.0f} px from where {} put the head ({:.2f}, "
          "{:.2f}, {:.2f}) m",
          cam, c.residual_px.count(cam) ? c.residual_px.at(cam) : -1.0,
          c.agreeing.empty() ? std::string("the 3-D track")
                             : fmt::format("{}", fmt::join(c.agreeing, ", ")),
          c.head_m[0], c.head_m[1], c.head_m[2]);
    else if (a == Agreement::Confirmed && logged == Agreement::Unconfirmed)
      spdlog::info("Camera {}: confirmed again by the consensus", cam);
    logged = a;
  }
  for (auto& hint : hints) {
    Peer* p = peers_.openWorker(hint.camera_id());
    if (!p) continue;
    v1::Envelope env;
    *env.mutable_reinit_hint() = hint;
    if (p->link.send(env, false)) {
      ++counters_.hints_sent;
      if (auto* e = registry_.entry(hint.camera_id())) ++e->counters.hints_sent;
    }
  }
}

std::optional<cv::Rect2d> Direction::headFor(const std::string& camera, std::uint64_t seq) const {
  const CameraEntry* e = registry_.entry(camera);
  if (!e) return std::nullopt;
  for (auto it = e->history.rbegin(); it != e->history.rend(); ++it) {
    if (it->seq() != seq) continue;
    if (it->status() != v1::TRACK_STATUS_TRACKING) return std::nullopt;
    const auto& s = it->estimate();
    return cv::Rect2d(s.x_px() - s.hx_px(), s.y_px() - s.hy_px(), 2 * s.hx_px(), 2 * s.hy_px());
  }
  return std::nullopt;
}

void Direction::chooseHeadPosePair() {
  std::vector<std::pair<double, std::string>> tracking;  // front rho, camera
  for (const auto& id : registry_.ids()) {
    const CameraEntry* e = registry_.entry(id);
    const auto* r = e ? e->latest() : nullptr;
    if (!r || !e->connected || r->status() != v1::TRACK_STATUS_TRACKING) continue;
    if (!coordinator_.camera(id)) continue;  // not calibrated
    tracking.emplace_back(frontRho(*r), id);
  }
  const std::array<std::string, 2> pair = editor::chooseHeadPosePair(head_pair_, tracking);
  if (pair == head_pair_) return;
  if (pair[0].empty())
    spdlog::info("Head pose: fewer than two calibrated cameras track; head crops off");
  else
    spdlog::info("Head pose: head crops from {} and {} (the best tracking cameras)", pair[0],
                 pair[1]);
  head_pair_ = pair;
  head_pose_->setPair(pair[0], pair[1]);
  updateStreamControl();
}

void Direction::applyHeadPose(std::int64_t now_us) {
  const HeadPoseSnapshot s = head_pose_->snapshot();
  const double age_s = static_cast<double>(now_us - s.capture_time_us) * 1e-6;
  const bool current =
      s.has_pose && s.reliable && age_s <= room_.headpose.max_age_s && s.pair == head_pair_;
  if (current != head_pose_current_) {
    head_pose_current_ = current;
    if (current)
      spdlog::info("Head pose: reliable (cameras {}, {}); yaw {:.0f} deg, reliability {:.2f}",
                   s.pair[0], s.pair[1], s.yaw_deg, s.reliability);
    else
      spdlog::info("Head pose: none current ({}); the director scores rho alone", s.status);
  }
  if (s.counters.poses_rejected > head_pose_rejected_logged_) {
    spdlog::warn(
        "Head pose: {} absurd pose(s) rejected (not finite, outside the room or too "
        "fast); {} in all",
        s.counters.poses_rejected - head_pose_rejected_logged_, s.counters.poses_rejected);
    head_pose_rejected_logged_ = s.counters.poses_rejected;
  }
  director_.setFaceAngles(current ? s.face_angle_deg : std::map<std::string, double>{});
}

}  // namespace roomcast::editor

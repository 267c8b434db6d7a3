// The editor's head-pose thread (see head_pose_service.hpp).
#include "roomcast/editor/head_pose_service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "roomcast/common/face_detector.hpp"
#include "roomcast/common/jpeg_header.hpp"
#include "roomcast/headpose/acquisition.hpp"
#include "roomcast/headpose/head_tracker.hpp"

namespace roomcast::editor {

namespace {

bool finiteVec(const cv::Vec3d& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

std::array<std::string, 2> chooseHeadPosePair(const std::array<std::string, 2>& current,
                                              std::vector<std::pair<double, std::string>> tracking,
                                              double switch_margin) {
  std::sort(tracking.rbegin(), tracking.rend());
  auto find = [&](const std::string& id) {
    return std::find_if(tracking.begin(), tracking.end(),
                        [&](const auto& t) { return t.second == id; });
  };
  auto rhoOf = [&](const std::string& id) {
    const auto it = find(id);
    return it == tracking.end() ? -1.0 : it->first;
  };
  std::array<std::string, 2> pair = current;
  for (auto& p : pair)
    if (!p.empty() && find(p) == tracking.end()) p.clear();  // no longer tracks
  for (auto& p : pair) {
    if (!p.empty()) continue;
    for (const auto& t : tracking)
      if (t.second != pair[0] && t.second != pair[1]) {
        p = t.second;
        break;
      }
  }
  if (!pair[0].empty() && !pair[1].empty()) {
    const int worst = rhoOf(pair[0]) < rhoOf(pair[1]) ? 0 : 1;
    for (const auto& t : tracking)
      if (t.second != pair[0] && t.second != pair[1] &&
          t.first > rhoOf(pair[worst]) + switch_margin) {
        pair[worst] = t.second;
        break;
      }
  }
  if (pair[0].empty() || pair[1].empty()) return {"", ""};
  if (pair[0] > pair[1]) std::swap(pair[0], pair[1]);
  return pair;
}

struct HeadPoseService::Impl {
  std::uint64_t generation = ~0ULL;
  std::array<int, 2> index{-1, -1};  // cameras_ indices of the pair
  std::unique_ptr<headpose::HeadPoseTracker> tracker;
  std::unique_ptr<UprightFaceDetector> detector;
  bool detector_failed = false;
  std::array<std::optional<HeadCrop>, 2> pending;  // newest crop per pair camera, unpaired
  std::array<cv::Mat, 2> canvas;                   // grey, calibrated size
  std::int64_t last_reliable_us = 0;
  cv::Vec3d last_position{0, 0, 0};
  std::optional<std::int64_t> lost_since_us;  // capture time of the first pair lost
};

HeadPoseService::HeadPoseService(std::vector<CameraModel> cameras, HeadPoseServiceParams params)
    : cameras_(std::move(cameras)), params_(params), impl_(std::make_unique<Impl>()) {}

HeadPoseService::~HeadPoseService() {
  stop();
}

void HeadPoseService::start() {
  if (thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = false;
  }
  thread_ = std::thread([this] { run(); });
}

void HeadPoseService::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void HeadPoseService::setPair(const std::string& a, const std::string& b) {
  std::lock_guard lock(mutex_);
  if (pair_[0] == a && pair_[1] == b) return;
  pair_ = {a, b};
  ++pair_generation_;
  ++snapshot_.counters.pair_changes;
  newest_.clear();
  snapshot_.pair = pair_;
}

std::array<std::string, 2> HeadPoseService::pair() const {
  std::lock_guard lock(mutex_);
  return pair_;
}

void HeadPoseService::offer(HeadCrop crop) {
  {
    std::lock_guard lock(mutex_);
    ++snapshot_.counters.crops;
    if (crop.camera_id != pair_[0] && crop.camera_id != pair_[1]) {
      ++snapshot_.counters.crops_rejected;  // a worker still sending after a pair change
      return;
    }
    auto [it, fresh] = newest_.try_emplace(crop.camera_id);
    if (!fresh) ++snapshot_.counters.crops_dropped;
    it->second = std::move(crop);
  }
  cv_.notify_one();
}

HeadPoseSnapshot HeadPoseService::snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

cv::Mat HeadPoseService::decodeCrop(const std::string& jpeg, const CameraModel& cam,
                                    const std::string& camera_id) {
  // The header first: a crop larger than its camera (or than max_image_pixels) is never
  // decoded, whatever its bytes say (a decoder allocates what the header declares).
  std::string why =
      checkJpegSize(jpeg, cam.image_size.width, cam.image_size.height, params_.max_image_pixels);
  bool decoder_failed = false;
  cv::Mat crop;
  if (why.empty()) {
    try {
      const cv::Mat buf(1, static_cast<int>(jpeg.size()), CV_8U, const_cast<char*>(jpeg.data()));
      crop = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
      if (crop.empty()) why = "the JPEG decoder failed";
    } catch (const std::exception& e) {  // cv::Exception, std::bad_alloc
      why = std::string("the JPEG decoder failed: ") + e.what();
    }
    decoder_failed = !why.empty();
  }
  if (why.empty()) return crop;
  std::uint64_t n = 0;
  {
    std::lock_guard lock(mutex_);
    HeadPoseCounters& c = snapshot_.counters;
    n = decoder_failed ? ++c.decode_errors : ++c.images_rejected;
  }
  // One line for the first, then one per hundred: a hostile worker must not flood the log.
  if (n % 100 == 1) {
    for (char& ch : why)
      if (ch == '\n' || ch == '\r') ch = ' ';
    spdlog::warn("Head pose: rejected a head crop of {}: {}; ignored ({} {} so far)", camera_id,
                 why, n, decoder_failed ? "decoder failures" : "images refused by their header");
  }
  return {};
}

void HeadPoseService::run() {
  for (;;) {
    try {
      loop();
      return;  // stopped
    } catch (const std::exception& e) {
      // Whatever the crops held, the editor goes on: this pair is dropped and the model is
      // acquired anew with the next one (loop() starts over from the thread's state).
      std::uint64_t n = 0;
      {
        std::lock_guard lock(mutex_);
        n = ++snapshot_.counters.errors;
      }
      impl_->generation = ~0ULL;
      impl_->pending = {};
      if (n % 100 == 1) {
        std::string what = e.what();
        for (char& ch : what)
          if (ch == '\n' || ch == '\r') ch = ' ';
        spdlog::error(
            "Head pose: processing a pair failed ({}); the model is acquired anew ({} failures "
            "so far)",
            what, n);
      }
    }
  }
}

void HeadPoseService::loop() {
  Impl& s = *impl_;
  for (;;) {
    std::map<std::string, HeadCrop> taken;
    std::array<std::string, 2> pair;
    std::uint64_t generation = 0;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !newest_.empty(); });
      if (stopping_) return;
      taken.swap(newest_);
      pair = pair_;
      generation = pair_generation_;
    }
    if (generation != s.generation) {
      // A new pair: a new tracker (its model's templates belong to the old cameras).
      s.generation = generation;
      s.tracker.reset();
      s.pending = {};
      s.index = {-1, -1};
      for (int k = 0; k < 2; ++k)
        for (std::size_t c = 0; c < cameras_.size(); ++c)
          if (!pair[k].empty() && cameras_[c].id == pair[k]) s.index[k] = static_cast<int>(c);
      if (s.index[0] >= 0 && s.index[1] >= 0) {
        s.tracker = std::make_unique<headpose::HeadPoseTracker>(
            std::vector<CameraModel>{cameras_[static_cast<std::size_t>(s.index[0])],
                                     cameras_[static_cast<std::size_t>(s.index[1])]});
        spdlog::info("Head pose: tracking with cameras {} and {} (model acquired anew)", pair[0],
                     pair[1]);
      }
    }
    if (!s.tracker) continue;
    std::uint64_t rejected = 0;
    for (auto& [id, crop] : taken) {
      const int k = id == pair[0] ? 0 : id == pair[1] ? 1 : -1;
      if (k < 0) continue;
      s.pending[static_cast<std::size_t>(k)] = std::move(crop);
    }
    if (!s.pending[0] || !s.pending[1]) continue;
    const std::int64_t dt = s.pending[0]->capture_time_us - s.pending[1]->capture_time_us;
    if (std::abs(static_cast<double>(dt)) > params_.pair_window_ms * 1e3) {
      // Not the same moment: keep the newer one, wait for its partner.
      s.pending[dt < 0 ? 0 : 1].reset();
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<cv::Mat> frames(2);
    std::vector<std::optional<cv::Point2d>> head_px(2);
    for (int k = 0; k < 2; ++k) {
      const HeadCrop& c = *s.pending[static_cast<std::size_t>(k)];
      const CameraModel& cam =
          cameras_[static_cast<std::size_t>(s.index[static_cast<std::size_t>(k)])];
      cv::Mat crop;
      if (c.jpeg) crop = decodeCrop(*c.jpeg, cam, pair[static_cast<std::size_t>(k)]);
      const cv::Rect at(c.offset_x_px, c.offset_y_px, crop.cols, crop.rows);
      if (crop.empty() || c.full_width_px != cam.image_size.width ||
          c.full_height_px != cam.image_size.height ||
          (at & cv::Rect({0, 0}, cam.image_size)) != at) {
        ++rejected;
        frames.clear();
        break;
      }
      cv::Mat& canvas = s.canvas[static_cast<std::size_t>(k)];
      if (canvas.size() != cam.image_size) canvas.create(cam.image_size, CV_8UC1);
      canvas.setTo(0);
      crop.copyTo(canvas(at));
      frames[static_cast<std::size_t>(k)] = canvas;
      head_px[static_cast<std::size_t>(k)] = c.head_px;
    }
    const std::int64_t capture_us = s.pending[0]->capture_time_us;
    std::vector<headpose::ViewHint> views;
    for (const auto& [id, view] : s.pending[0]->views)
      for (const CameraModel& cam : cameras_)
        if (cam.id == id) views.push_back({cam.centre(), view.best_view, view.front_rho});
    s.pending = {};
    if (frames.empty()) {
      std::lock_guard lock(mutex_);
      snapshot_.counters.crops_rejected += rejected;
      continue;
    }
    // The colour trackers' head centre: their ellipse centres triangulated.
    std::optional<cv::Vec3d> head;
    if (head_px[0] && head_px[1]) {
      const std::vector<CameraModel> cams{s.tracker->cameras()[0], s.tracker->cameras()[1]};
      const std::vector<cv::Point2d> px{*head_px[0], *head_px[1]};
      if (auto X = triangulate(cams, px); X && reprojectionRms(cams, px, *X) < 8.0) head = X;
    }
    std::string acq_error;
    bool acquired = false;
    if (s.tracker->lost() && !s.lost_since_us) s.lost_since_us = capture_us;
    const bool reacquire =
        s.tracker->lost() &&
        static_cast<double>(capture_us - *s.lost_since_us) >= params_.reacquire_after_s * 1e6;
    if (!s.tracker->hasModel() || reacquire) {
      if (!s.detector && !s.detector_failed) {
        try {
          s.detector = std::make_unique<UprightFaceDetector>();
        } catch (const std::exception& e) {
          s.detector_failed = true;
          spdlog::error("Head pose: no face detector ({}): the facial model cannot be acquired",
                        e.what());
        }
      }
      if (s.detector) {
        headpose::AcquisitionParams acq_params;
        acq_params.model.colour_centre_in_head_m = params_.colour_centre_in_head_m;
        const auto acq =
            headpose::acquireAutomatic(s.tracker->cameras(), frames, *s.detector, acq_params, head);
        if (acq.ok) {
          s.tracker->setModel(acq.model, acq.pose);
          acquired = true;
          s.lost_since_us.reset();
          spdlog::info("Head pose: facial model acquired from {} view(s) of {}, {}; tracking",
                       acq.views, pair[0], pair[1]);
        } else {
          acq_error = acq.error;
        }
      }
      if (!acquired && !s.tracker->hasModel()) {
        std::lock_guard lock(mutex_);
        ++snapshot_.counters.pairs;
        ++snapshot_.counters.acquisition_failures;
        snapshot_.last_error = acq_error;
        continue;
      }
    }
    if (head) s.tracker->hintPosition(*head);
    s.tracker->hintViews(views);
    const headpose::HeadPoseResult r = s.tracker->track(frames);
    if (!s.tracker->lost()) s.lost_since_us.reset();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // Absurd values are rejected, counted, and never published.
    bool absurd = false;
    if (r.reliable) {
      const cv::Vec3d& p = r.position_m;
      absurd = !finiteVec(p) || !finiteVec(r.forward) || !std::isfinite(r.reliability) ||
               r.reliability < 0 || r.reliability > 1.0001;
      for (int k = 0; k < 3 && !absurd; ++k)
        absurd = p[k] < params_.room_min_m[k] || p[k] > params_.room_max_m[k];
      if (!absurd && s.last_reliable_us > 0 && capture_us > s.last_reliable_us) {
        const double dt_s = static_cast<double>(capture_us - s.last_reliable_us) * 1e-6;
        absurd = dt_s < 1.0 && cv::norm(p - s.last_position) > params_.max_speed_m_s * dt_s + 0.05;
      }
    }
    std::lock_guard lock(mutex_);
    HeadPoseCounters& n = snapshot_.counters;
    ++n.pairs;
    n.acquisitions += acquired;
    n.recoveries += r.recovered;
    snapshot_.ms = ms;
    if (absurd) {
      ++n.poses_rejected;
      spdlog::debug("Head pose: rejected an absurd pose at ({:.2f}, {:.2f}, {:.2f}) m",
                    r.position_m[0], r.position_m[1], r.position_m[2]);
      snapshot_.reliable = false;
      snapshot_.status = "lost";
      snapshot_.why_lost = "absurd pose rejected";
      continue;
    }
    snapshot_.status = headpose::statusName(r.status);
    snapshot_.why_lost = r.why_lost;
    snapshot_.reliable = r.reliable;
    snapshot_.reliability = r.reliability;
    if (!r.reliable) {
      ++n.lost;
      continue;
    }
    ++n.reliable;
    s.last_reliable_us = capture_us;
    s.last_position = r.position_m;
    snapshot_.has_pose = true;
    snapshot_.position_m = r.position_m;
    snapshot_.forward = r.forward;
    snapshot_.right = cv::Vec3d(r.pose.R(0, 0), r.pose.R(1, 0), r.pose.R(2, 0));
    snapshot_.up = cv::Vec3d(r.pose.R(0, 2), r.pose.R(1, 2), r.pose.R(2, 2));
    snapshot_.yaw_deg = r.yaw_deg;
    snapshot_.pitch_deg = r.pitch_deg;
    snapshot_.capture_time_us = capture_us;
    snapshot_.face_angle_deg.clear();
    for (const auto& cam : cameras_)
      snapshot_.face_angle_deg[cam.id] = headpose::faceCameraAngleDeg(r.pose, cam);
  }
}

}  // namespace roomcast::editor

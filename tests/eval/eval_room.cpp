// roomcast-eval room: real footage in the loop. The real editor and one real worker per video
// file (eval_loopback.hpp, as `roomcast-eval director` runs them) over loopback, each camera at
// its own frame rate: frame k of every video is due at a common frame-0 moment plus k / fps and
// is stamped with that time, and the worker reads the file losslessly (a frame the tracker is
// late for is late, not dropped), so each camera's reports follow its file's frame times. With
// hand labels of the target's head (eval_labels.hpp) it measures what a viewer would notice:
// per camera and over all, the fraction of labelled frames tracking on the target, false
// tracking (seconds `tracking` while not on the target, longest false lock), frames to
// re-acquire, hints sent, and the fraction of programme frames on a camera that shows the
// target. Without labels: false locks on static spots and each camera's status time-line.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "eval_labels.hpp"
#include "eval_loopback.hpp"
#include "eval_registry.hpp"
#include "eval_stats.hpp"
#include "roomcast/common/camera.hpp"
#include "roomcast/common/clock.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/worker/capture_source.hpp"

namespace {

namespace v1 = roomcast::v1;
using nlohmann::json;
using roomcast::eval::CameraLabels;
using roomcast::eval::HeadLabel;
using roomcast::eval::Labels;
using roomcast::eval::LockFigures;
using roomcast::eval::LockFrame;

struct Options {
  std::string config;
  std::vector<std::string> videos;  // cam=PATH
  std::string labels;
  std::string enrol;  // cam@frame
  bool json_out = false;
  bool no_hints = false;
  bool realtime = false;
  double static_px = 4.0;
  double static_s = 2.0;
  int reacquire_hidden_frames = 5;
};

// The run's media time in lockstep (the default; --realtime runs on the wall clock instead).
// Every camera's frame k is due at k / fps of its file. Media time stands at the earliest
// frame not yet delivered, and moves on only when every camera has delivered the frames due
// by then and the editor has accepted their reports: however slow the machine, each camera
// runs at its own frame rate relative to the others and the editor sees the moment it would
// see live (its clock is the media time: director, hints, camera health, programme). What
// stays real: the workers' threads and the wire, so a hint may reach a worker one frame
// later than live. Thread-safe: sources wait in grab(), the editor reads now() and reports
// arrive on its io thread, the driver thread advances.
class MediaClock {
 public:
  explicit MediaClock(std::size_t cameras) : cams_(cameras) {}
  ~MediaClock() { stop(); }

  // Starts media time 0 at the current wall clock; the driver thread advances it.
  void start() {
    epoch_wall_us_ = roomcast::wallTimeUs();
    epoch_mono_us_ = roomcast::monotonicUs();
    started_.store(true);
    driver_ = std::thread([this] { drive(); });
  }
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (driver_.joinable()) driver_.join();
  }
  std::int64_t epochWallUs() const { return epoch_wall_us_; }
  std::int64_t epochMonoUs() const { return epoch_mono_us_; }
  // The editor's time: the wall clocks until start(), then the epoch plus media time.
  roomcast::editor::EditorTime now() const {
    if (!started_.load()) return roomcast::editor::EditorTime::now();
    const std::int64_t m = media_us_.load();
    return {epoch_wall_us_ + m, epoch_mono_us_ + m};
  }
  // A source waits until its frame due at `due_us` may be delivered; false after `timeout`.
  bool waitUntil(std::int64_t due_us, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] {
      return stop_ || (started_.load() && media_us_.load() >= due_us);
    }) && !stop_;
  }
  void delivered(std::size_t cam, std::int64_t next_due_us) {
    {
      std::lock_guard lock(mutex_);
      ++cams_[cam].delivered;
      cams_[cam].next_due_us = next_due_us;
    }
    cv_.notify_all();
  }
  void ended(std::size_t cam) {
    {
      std::lock_guard lock(mutex_);
      cams_[cam].ended = true;
    }
    cv_.notify_all();
  }
  void reported(std::size_t cam) {
    {
      std::lock_guard lock(mutex_);
      ++cams_[cam].reported;
    }
    cv_.notify_all();
  }
  // Times the driver moved on without every report (one lost or rejected; 5 s of waiting).
  std::uint64_t stalls() const { return stalls_.load(); }

 private:
  struct Cam {
    std::uint64_t delivered = 0, reported = 0;
    std::int64_t next_due_us = 0;
    bool ended = false;
  };
  void drive() {
    std::unique_lock lock(mutex_);
    auto waited_since = std::chrono::steady_clock::now();
    while (!stop_) {
      const std::int64_t m = media_us_.load();
      bool ready = true, any = false;
      std::int64_t next = std::numeric_limits<std::int64_t>::max();
      for (const Cam& c : cams_) {
        if (c.ended) continue;
        any = true;
        if (c.next_due_us <= m || c.reported < c.delivered) ready = false;
        next = std::min(next, c.next_due_us);
      }
      if (!any) return;
      const bool stalled =
          std::chrono::steady_clock::now() - waited_since > std::chrono::seconds(5);
      if ((ready || stalled) && next > m && next != std::numeric_limits<std::int64_t>::max()) {
        if (!ready) ++stalls_;
        media_us_.store(next);
        waited_since = std::chrono::steady_clock::now();
        lock.unlock();
        cv_.notify_all();
        lock.lock();
        continue;
      }
      cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Cam> cams_;
  std::atomic<bool> started_{false};
  std::atomic<std::int64_t> media_us_{0};
  std::int64_t epoch_wall_us_ = 0, epoch_mono_us_ = 0;
  bool stop_ = false;
  std::atomic<std::uint64_t> stalls_{0};
  std::thread driver_;
};

// A video file read losslessly, each frame delivered no earlier than its time (frame k at
// k / fps after frame 0) and stamped with it: on the MediaClock (lockstep), or on the wall
// clock from `startAt` (--realtime; a frame the worker is late for is handed over late, never
// skipped). Used by one thread (the worker's capture thread), as every CaptureSource.
class ScheduledSource final : public roomcast::worker::CaptureSource {
 public:
  ScheduledSource(std::unique_ptr<roomcast::worker::CaptureSource> file, MediaClock* clock,
                  std::size_t index)
      : file_(std::move(file)), clock_(clock), index_(index) {}
  void startAt(std::int64_t wall_us) {
    epoch_wall_us_ = wall_us;
    epoch_mono_us_ = roomcast::monotonicUs() + (wall_us - roomcast::wallTimeUs());
  }
  int open() override { return file_->open(); }
  void close() override { file_->close(); }
  std::shared_ptr<roomcast::worker::Frame> grab(std::chrono::milliseconds timeout) override {
    const std::int64_t due_us = dueUs(next_);
    if (clock_) {
      if (!clock_->waitUntil(due_us, timeout)) return nullptr;
      epoch_wall_us_ = clock_->epochWallUs();
      epoch_mono_us_ = clock_->epochMonoUs();
    } else {
      const std::int64_t wait_us = epoch_mono_us_ + due_us - roomcast::monotonicUs();
      if (wait_us > timeout.count() * 1000) {
        std::this_thread::sleep_for(timeout);
        return nullptr;
      }
      if (wait_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait_us));
    }
    auto frame = file_->grab(timeout);
    if (!frame) {
      if (clock_ && file_->state() != roomcast::worker::SourceState::Online) clock_->ended(index_);
      return nullptr;
    }
    frame->capture_wall_us = epoch_wall_us_ + due_us;
    frame->capture_mono_us = epoch_mono_us_ + due_us;
    ++next_;
    if (clock_) clock_->delivered(index_, dueUs(next_));
    return frame;
  }
  roomcast::worker::SourceState state() const override { return file_->state(); }
  std::string offlineReason() const override { return file_->offlineReason(); }
  roomcast::worker::SourceInfo info() const override {
    auto i = file_->info();
    i.live = false;  // lossless: the capture thread waits for the tracker
    return i;
  }

 private:
  std::int64_t dueUs(std::int64_t k) const {
    const double fps = file_->info().fps > 0 ? file_->info().fps : 30.0;
    return static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e6 / fps));
  }
  std::unique_ptr<roomcast::worker::CaptureSource> file_;
  MediaClock* clock_;
  std::size_t index_;
  std::int64_t epoch_wall_us_ = 0, epoch_mono_us_ = 0;
  std::int64_t next_ = 0;
};

struct Video {
  std::string camera, path;
  int width = 0, height = 0;
  double fps = 0;
  long frames = 0;
  std::string calibration_note;  // what the calibration rule did
};

std::vector<Video> parseVideos(const Options& opt, const roomcast::RoomConfig& room) {
  std::vector<Video> out;
  for (const std::string& v : opt.videos) {
    const auto eq = v.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
      throw roomcast::ConfigError("--videos", 0, v, "expected CAMERA=PATH");
    Video vid;
    vid.camera = v.substr(0, eq);
    vid.path = v.substr(eq + 1);
    if (!room.camera(vid.camera))
      throw roomcast::ConfigError(room.file, 0, "cameras",
                                  "no camera '" + vid.camera + "' (from --videos " + v + ")");
    for (const auto& o : out)
      if (o.camera == vid.camera)
        throw roomcast::ConfigError("--videos", 0, v, "camera " + vid.camera + " given twice");
    cv::VideoCapture cap;
    if (!std::filesystem::is_regular_file(vid.path) ||
        (!cap.open(vid.path, cv::CAP_FFMPEG) && !cap.open(vid.path, cv::CAP_ANY)))
      throw roomcast::ConfigError(vid.path, 0, "", "cannot read this video (--videos " + v + ")");
    vid.width = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    vid.height = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
    vid.fps = cap.get(cv::CAP_PROP_FPS);
    if (!(vid.fps > 0 && vid.fps < 1000)) vid.fps = 30.0;
    vid.frames = static_cast<long>(cap.get(cv::CAP_PROP_FRAME_COUNT));
    // The calibration against the video (common's rule); the editor applies the same to the
    // worker's hello, this only refuses early with both file names.
    const roomcast::CameraSection& section = *room.camera(vid.camera);
    const roomcast::CameraModel model = roomcast::cameraModel(room, section);
    const auto fit = roomcast::fitCalibrationToFrame(
        model, {vid.width, vid.height},
        section.calibration.empty() ? "the synthetic pose in " + room.file : section.calibration,
        "video " + vid.path);
    if (!fit.ok) throw roomcast::ConfigError(room.file, 0, "cameras." + vid.camera, fit.message);
    vid.calibration_note = fit.adjusted ? fit.message : "fits";
    out.push_back(std::move(vid));
  }
  return out;
}

// --enrol CAM@FRAME: the target's front model from the labelled head of that frame, written
// as roomcast-enroll --video --frame --ellipse --view front --config ROOM writes it.
std::string enrolFromLabel(const Options& opt, const roomcast::RoomConfig& room,
                           const std::vector<Video>& videos, const Labels& labels,
                           const std::string& out_path, std::string& what) {
  const auto at = opt.enrol.find('@');
  if (at == std::string::npos)
    throw roomcast::ConfigError("--enrol", 0, opt.enrol, "expected CAMERA@FRAME");
  const std::string cam = opt.enrol.substr(0, at);
  long frame = -1;
  try {
    std::size_t used = 0;
    frame = std::stol(opt.enrol.substr(at + 1), &used);
    if (used != opt.enrol.size() - at - 1) frame = -1;
  } catch (const std::exception&) {
    frame = -1;
  }
  if (frame < 0) throw roomcast::ConfigError("--enrol", 0, opt.enrol, "FRAME must be >= 0");
  const auto vid =
      std::find_if(videos.begin(), videos.end(), [&](const Video& v) { return v.camera == cam; });
  if (vid == videos.end())
    throw roomcast::ConfigError("--enrol", 0, opt.enrol, "no --videos for camera " + cam);
  const auto lc = labels.cameras.find(cam);
  const auto lf = lc == labels.cameras.end() ? decltype(lc->second.frames)::const_iterator{}
                                             : lc->second.frames.find(frame);
  if (lc == labels.cameras.end() || lf == lc->second.frames.end() || !lf->second.visible)
    throw roomcast::ConfigError(labels.file, 0, "cameras." + cam,
                                fmt::format("frame {} has no visible head label to enrol from "
                                            "(--enrol {})",
                                            frame, opt.enrol));
  cv::VideoCapture cap(vid->path);
  cv::Mat img;
  for (long k = 0; k <= frame; ++k)
    if (!cap.read(img))
      throw roomcast::ConfigError(vid->path, 0, "", fmt::format("has no frame {}", frame));
  const HeadLabel& l = lf->second;
  const auto layout = roomcast::tracking::paramsFromSection(room.tracker).layout;
  roomcast::tracking::TargetModel m;
  if (!roomcast::tracking::makeTargetModel("front", img, {l.x, l.y, l.hx, l.hy}, layout, m))
    throw roomcast::ConfigError(
        labels.file, 0, "cameras." + cam,
        fmt::format("the head ellipse of frame {} is outside the image", frame));
  roomcast::tracking::saveModelFile(out_path, {m});
  what = fmt::format("front model from {} frame {} (ellipse {:.0f},{:.0f} {:.0f}x{:.0f})", cam,
                     frame, l.x, l.y, l.hx, l.hy);
  return out_path;
}

bool isTracking(const roomcast::eval::ReportRow* r) {
  return r && r->status == v1::TRACK_STATUS_TRACKING;
}

const char* statusName(v1::TrackStatus s) {
  switch (s) {
    case v1::TRACK_STATUS_TRACKING:
      return "tracking";
    case v1::TRACK_STATUS_SEARCHING:
      return "searching";
    case v1::TRACK_STATUS_LOST:
      return "lost";
    default:
      return "idle";
  }
}

// Runs of one status over the camera's frames 0..frames-1 ("none": no report for the frame).
json statusTimeline(const std::map<std::uint64_t, roomcast::eval::ReportRow>& rows, long frames) {
  json runs = json::array();
  std::string cur;
  long from = 0;
  for (long k = 0; k <= frames; ++k) {
    std::string s;
    if (k < frames) {
      const auto it = rows.find(static_cast<std::uint64_t>(k));
      s = it == rows.end() ? "none" : statusName(it->second.status);
    }
    if (s != cur) {
      if (!cur.empty()) runs.push_back({{"status", cur}, {"from", from}, {"to", k - 1}});
      cur = s;
      from = k;
    }
  }
  return runs;
}

// Static-spot locks, checkable without labels: runs of `tracking` frames whose estimate stays
// within static_px of the run's first estimate for longer than static_s (a person's head
// moves; a chair does not). Seconds in such runs beyond the first static_s, and the longest.
json staticLocks(const std::map<std::uint64_t, roomcast::eval::ReportRow>& rows, long frames,
                 double fps, const Options& opt) {
  double total_s = 0, longest_s = 0;
  int count = 0;
  long start = -1;
  cv::Point2d anchor;
  auto close = [&](long end) {  // the run start..end-1
    if (start < 0) return;
    const double s = static_cast<double>(end - start) / fps;
    if (s > opt.static_s) {
      ++count;
      total_s += s;
      longest_s = std::max(longest_s, s);
    }
    start = -1;
  };
  for (long k = 0; k < frames; ++k) {
    const auto it = rows.find(static_cast<std::uint64_t>(k));
    const roomcast::eval::ReportRow* r = it == rows.end() ? nullptr : &it->second;
    if (!isTracking(r)) {
      close(k);
      continue;
    }
    const cv::Point2d p(r->x, r->y);
    if (start >= 0 && std::hypot(p.x - anchor.x, p.y - anchor.y) > opt.static_px) close(k);
    if (start < 0) {
      start = k;
      anchor = p;
    }
  }
  close(frames);
  return {
      {"static_locks", count}, {"static_lock_s", total_s}, {"longest_static_lock_s", longest_s}};
}

struct Reacquisition {
  std::vector<double> frames;
  int censored = 0;
  json episodes = json::array();
};

// Re-acquisition over the labelled frames of one camera. An episode starts where the camera
// should get the head back: the first labelled visible frame after at least
// `hidden_frames` labelled frames without the head (it came back into view, or out from
// behind someone), or the first labelled visible frame where it is no longer tracking on the
// head after it was (it lost or left the head while still seeing it). It ends at the first
// labelled frame tracking on the head; censored (counted to its end) when the head leaves
// again or the labels end first. Frames are video frames.
void reacquisition(const CameraLabels& labels,
                   const std::map<std::uint64_t, roomcast::eval::ReportRow>& rows,
                   const std::string& camera, const Options& opt, Reacquisition& out) {
  long hidden = 0;
  bool was_on = false, seen = false;
  long episode_start = -1;
  std::string why;
  long last = -1;
  auto finish = [&](long end_frame, bool found) {
    const double n = static_cast<double>(end_frame - episode_start);
    out.frames.push_back(n);
    if (!found) ++out.censored;
    out.episodes.push_back({{"camera", camera},
                            {"from_frame", episode_start},
                            {"frames", n},
                            {"after", why},
                            {"reacquired", found}});
    episode_start = -1;
  };
  for (const auto& [k, l] : labels.frames) {
    last = k;
    const auto it = rows.find(static_cast<std::uint64_t>(k));
    const roomcast::eval::ReportRow* r = it == rows.end() ? nullptr : &it->second;
    const bool on =
        l.visible && isTracking(r) && roomcast::eval::onTarget(r->x, r->y, l.x, l.y, l.hx, l.hy);
    if (!l.visible) {
      if (episode_start >= 0) finish(k, false);
      ++hidden;
      was_on = false;
      continue;
    }
    if (episode_start < 0) {
      if (seen && hidden >= opt.reacquire_hidden_frames && !on) {
        episode_start = k;
        why = "reappeared";
      } else if (was_on && !on) {
        episode_start = k;
        why = "lost";
      }
    }
    if (on && episode_start >= 0) finish(k, true);
    hidden = 0;
    seen = true;
    was_on = on;
  }
  if (episode_start >= 0) finish(last + 1, false);
}

int run(const Options& opt) {
  roomcast::RoomConfig room = roomcast::loadRoomConfig(opt.config);
  if (opt.no_hints) room.epipolar.enabled = false;
  const std::vector<Video> videos = parseVideos(opt, room);
  // The room as the run knows it: only the cameras that have a video.
  std::vector<roomcast::CameraSection> kept;
  for (const auto& c : room.cameras)
    if (std::any_of(videos.begin(), videos.end(), [&](const Video& v) { return v.camera == c.id; }))
      kept.push_back(c);
  room.cameras = kept;
  if (!room.camera(room.director.wide_camera)) room.director.wide_camera = room.cameras[0].id;

  Labels labels;
  const bool labelled = !opt.labels.empty();
  if (labelled) {
    labels = roomcast::eval::loadLabels(opt.labels);
    for (const auto& v : videos) {
      const auto it = labels.cameras.find(v.camera);
      if (it == labels.cameras.end()) continue;
      if (it->second.width != v.width || it->second.height != v.height)
        throw roomcast::ConfigError(
            opt.labels, 0, "cameras." + v.camera,
            fmt::format(
                "labelled at {}x{} but video {} is {}x{} (labels are in the video's pixels)",
                it->second.width, it->second.height, v.path, v.width, v.height));
    }
  }
  if (!opt.enrol.empty() && !labelled)
    throw roomcast::ConfigError("--enrol", 0, opt.enrol, "needs --labels (the head to enrol)");

  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / fmt::format("roomcast-eval-room-{}", ::getpid());
  std::filesystem::create_directories(tmp);
  std::string enrolment = room.tracker.models.empty() ? "" : "room models " + room.tracker.models;
  roomcast::eval::LoopbackRoom::Options lo;
  if (!opt.enrol.empty())
    lo.models_file =
        enrolFromLabel(opt, room, videos, labels, (tmp / "enrolled.yml").string(), enrolment);
  if (enrolment.empty())
    throw roomcast::ConfigError(opt.config, 0, "tracker.models",
                                "no target models: name a model file there, or give --enrol "
                                "CAMERA@FRAME with --labels");

  roomcast::eval::LoopbackResult res;
  std::uint64_t stalls = 0;
  {
    std::unique_ptr<MediaClock> media;
    std::map<std::string, std::size_t> index;
    for (std::size_t i = 0; i < videos.size(); ++i) index[videos[i].camera] = i;
    if (!opt.realtime) {
      media = std::make_unique<MediaClock>(videos.size());
      lo.clock = [m = media.get()] { return m->now(); };
      lo.on_report = [m = media.get(), &index](const v1::TrackReport& r) {
        if (auto it = index.find(r.camera_id()); it != index.end()) m->reported(it->second);
      };
    }
    roomcast::eval::LoopbackRoom loop(room, lo);
    std::vector<ScheduledSource*> scheduled;
    for (std::size_t i = 0; i < videos.size(); ++i) {
      const Video& v = videos[i];
      std::string error;
      auto file = roomcast::worker::createCaptureSource("file:" + v.path, error);
      if (!file) throw std::runtime_error(v.path + ": " + error);
      auto src = std::make_unique<ScheduledSource>(std::move(file), media.get(), i);
      if (src->open() < 0) throw std::runtime_error(v.path + ": " + src->offlineReason());
      scheduled.push_back(src.get());
      loop.addWorker(v.camera, std::move(src));
    }
    if (media) {
      // Media time starts once every worker is connected and has its configuration (a
      // report made before would go to nobody, and the lockstep would wait for it).
      loop.startWorkers();
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      for (;;) {
        std::size_t online = 0;
        for (const auto& m : loop.editor().core().cameraMetrics(media->now()))
          if (m.state != roomcast::editor::CameraState::Offline) ++online;
        if (online == videos.size()) break;
        if (std::chrono::steady_clock::now() > give_up)
          throw std::runtime_error(fmt::format(
              "only {} of {} workers connected to the editor within 20 s", online, videos.size()));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // WorkerConfig applied
      loop.markStart();
      media->start();
    } else {
      // Frame 0 of every camera one second from now: time for the workers to connect and
      // get their configuration.
      const std::int64_t epoch_us = roomcast::wallTimeUs() + 1'000'000;
      for (auto* s : scheduled) s->startAt(epoch_us);
      loop.startWorkers();
      const std::int64_t wait_us = epoch_us - roomcast::wallTimeUs();
      if (wait_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait_us));
      loop.markStart();
    }
    loop.waitWorkers();
    res = loop.finish();
    if (media) {
      media->stop();
      stalls = media->stalls();
    }
  }
  std::filesystem::remove_all(tmp);

  // ---- figures
  json j;
  j["room"] = opt.config;
  j["labels"] = labelled ? json(opt.labels) : json(nullptr);
  if (labelled) {
    j["clip"] = labels.clip;
    j["target"] = labels.target;
  }
  j["enrolment"] = enrolment;
  j["hints_enabled"] = room.epipolar.enabled;
  j["pacing"] = opt.realtime ? "realtime" : "lockstep";
  j["lockstep_stalls"] = stalls;
  j["rejected_values"] = res.rejected_values;
  LockFigures all;
  Reacquisition reacq_all;
  json cams = json::object();
  std::map<std::string, const Video*> by_id;
  for (const auto& v : videos) by_id[v.camera] = &v;
  for (const auto& v : videos) {
    const auto& rows = res.reports[v.camera];
    json c;
    c["video"] = v.path;
    c["width"] = v.width;
    c["height"] = v.height;
    c["fps"] = v.fps;
    c["frames"] = v.frames;
    c["calibration"] = v.calibration_note;
    c["reports"] = rows.size();
    c["frames_processed"] = res.frames_processed[v.camera];
    std::vector<double> delay_ms;
    std::size_t tracking = 0;
    for (const auto& [seq, r] : rows) {
      delay_ms.push_back(static_cast<double>(r.received_us - r.capture_time_us) * 1e-3);
      if (r.status == v1::TRACK_STATUS_TRACKING) ++tracking;
    }
    c["report_delay_ms_p50"] = roomcast::eval::percentile(delay_ms, 50);
    c["report_delay_ms_max"] = roomcast::eval::percentile(delay_ms, 100);
    c["tracking_fraction_all_frames"] =
        v.frames > 0 ? static_cast<double>(tracking) / static_cast<double>(v.frames) : 0.0;
    c["hints_sent"] = res.hints_per_camera[v.camera];
    c["status_timeline"] = statusTimeline(rows, v.frames);
    c.update(staticLocks(rows, v.frames, v.fps, opt));
    const auto lc = labelled ? labels.cameras.find(v.camera) : labels.cameras.end();
    if (lc != labels.cameras.end() && !lc->second.frames.empty()) {
      std::vector<LockFrame> frames;
      // How close a lock on the head is: the estimate's distance from the labelled centre in
      // head half axes (onTarget allows 1.5, generous where a head fills a fifth of the image).
      std::vector<double> centre_error;
      for (const auto& [k, l] : lc->second.frames) {
        if (v.frames > 0 && k >= v.frames) continue;
        const auto it = rows.find(static_cast<std::uint64_t>(k));
        const roomcast::eval::ReportRow* r = it == rows.end() ? nullptr : &it->second;
        LockFrame f;
        f.visible = l.visible;
        f.tracking = isTracking(r);
        f.on_target = l.visible && r && roomcast::eval::onTarget(r->x, r->y, l.x, l.y, l.hx, l.hy);
        if (f.tracking && f.on_target)
          centre_error.push_back(std::hypot((r->x - l.x) / l.hx, (r->y - l.y) / l.hy));
        frames.push_back(f);
      }
      c["on_target_centre_error_p50"] = roomcast::eval::percentile(centre_error, 50);
      c["on_target_centre_error_p90"] = roomcast::eval::percentile(centre_error, 90);
      // Sparse labels (every n-th frame) stand for the frames between them: the figures in
      // seconds use the labelled frames' own rate.
      const long span = lc->second.frames.rbegin()->first - lc->second.frames.begin()->first + 1;
      const double label_fps =
          v.fps * static_cast<double>(frames.size()) / static_cast<double>(std::max(1L, span));
      const LockFigures f = roomcast::eval::lockFigures(frames, label_fps);
      all.add(f);
      Reacquisition re;
      reacquisition(lc->second, rows, v.camera, opt, re);
      c["labelled_frames"] = f.frames;
      c["visible_frames"] = f.visible;
      c["tracking_on_target"] = f.trackingOnTarget();
      c["false_tracking_fraction"] = f.falseFraction();
      c["false_tracking_s"] = f.falseSeconds();
      c["longest_false_lock_s"] = f.longestFalseSeconds();
      c["reacquire_frames_median"] = roomcast::eval::percentile(re.frames, 50);
      c["reacquire_episodes"] = re.episodes;
      reacq_all.frames.insert(reacq_all.frames.end(), re.frames.begin(), re.frames.end());
      reacq_all.censored += re.censored;
    }
    cams[v.camera] = c;
  }
  j["cameras"] = cams;
  json overall;
  overall["hints_sent"] = res.hints;
  overall["cuts"] = res.cuts.empty() ? 0 : res.cuts.size() - 1;
  overall["programme_frames"] = res.programme.size();
  overall["cpu_cores_used"] = res.elapsed_s > 0 ? res.cpu_s / res.elapsed_s : 0;
  overall["elapsed_s"] = res.elapsed_s;
  if (labelled) {
    overall["labelled_frames"] = all.frames;
    overall["tracking_on_target"] = all.trackingOnTarget();
    overall["false_tracking_fraction"] = all.falseFraction();
    overall["false_tracking_s"] = all.falseSeconds();
    overall["longest_false_lock_s"] = all.longestFalseSeconds();
    overall["reacquire_frames_median"] = roomcast::eval::percentile(reacq_all.frames, 50);
    overall["reacquire_episodes"] = reacq_all.frames.size();
    overall["reacquire_censored"] = reacq_all.censored;
    // Programme frames whose camera's frame of that number is labelled: does it show the head?
    std::size_t scored = 0, shows = 0;
    for (const auto& [cam, seq] : res.programme) {
      const auto lc = labels.cameras.find(cam);
      if (lc == labels.cameras.end()) continue;
      const auto lf = lc->second.frames.find(static_cast<long>(seq));
      if (lf == lc->second.frames.end()) continue;
      ++scored;
      if (lf->second.visible) ++shows;
    }
    overall["programme_scored_frames"] = scored;
    overall["programme_shows_target"] =
        scored ? static_cast<double>(shows) / static_cast<double>(scored) : 0.0;
  }
  j["overall"] = overall;
  json cuts = json::array();
  for (const auto& c : res.cuts)
    cuts.push_back({{"t_s", static_cast<double>(c.time_us - res.cuts.front().time_us) * 1e-6},
                    {"from", c.from},
                    {"to", c.to},
                    {"reason", c.reason}});
  j["cut_list"] = cuts;

  if (opt.json_out) {
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::cout << fmt::format("room {} with {} cameras{}; enrolment: {}\n", opt.config, videos.size(),
                           labelled ? ", labels " + opt.labels : ", no labels", enrolment);
  const auto num = [](const json& c, const char* k) {
    return c.contains(k) ? fmt::format("{:.3f}", c[k].get<double>()) : std::string("-");
  };
  std::cout << fmt::format("  {:8} {:>7} {:>9} {:>8} {:>8} {:>8} {:>8} {:>6} {:>9}\n", "camera",
                           "frames", "on_target", "false_s", "longest", "reacq", "static_s",
                           "hints", "delay_ms");
  for (const auto& [id, c] : j["cameras"].items())
    std::cout << fmt::format("  {:8} {:>7} {:>9} {:>8} {:>8} {:>8} {:>8.2f} {:>6} {:>9.1f}\n", id,
                             c["reports"].get<std::size_t>(), num(c, "tracking_on_target"),
                             num(c, "false_tracking_s"), num(c, "longest_false_lock_s"),
                             num(c, "reacquire_frames_median"), c["static_lock_s"].get<double>(),
                             c["hints_sent"].get<std::uint64_t>(),
                             c["report_delay_ms_p50"].get<double>());
  std::cout << fmt::format("  {:8} {:>7} {:>9} {:>8} {:>8} {:>8} {:>8} {:>6}\n", "all",
                           overall.value("labelled_frames", std::size_t{0}),
                           num(overall, "tracking_on_target"), num(overall, "false_tracking_s"),
                           num(overall, "longest_false_lock_s"),
                           num(overall, "reacquire_frames_median"), "", res.hints);
  if (labelled)
    std::cout << fmt::format("  programme on a camera showing the target: {} of {} frames\n",
                             num(overall, "programme_shows_target"),
                             overall["programme_scored_frames"].get<std::size_t>());
  for (const auto& [id, c] : j["cameras"].items()) {
    std::string line;
    for (const auto& r : c["status_timeline"])
      line += fmt::format(" {} {}-{}", r["status"].get<std::string>(), r["from"].get<long>(),
                          r["to"].get<long>());
    std::cout << fmt::format("  {} ({}):{}\n", id, c["calibration"].get<std::string>(), line);
    if (c.contains("on_target_centre_error_p50"))
      std::cout << fmt::format(
          "    on the head: estimate {} / {} head half axes from its centre "
          "(median / p90)\n",
          num(c, "on_target_centre_error_p50"), num(c, "on_target_centre_error_p90"));
  }
  std::cout << "  cut list:\n";
  for (const auto& c : cuts)
    std::cout << fmt::format("    {:7.2f} s  {:>6} -> {:<6} {}\n", c["t_s"].get<double>(),
                             c["from"].get<std::string>(), c["to"].get<std::string>(),
                             c["reason"].get<std::string>());
  return 0;
}

const roomcast::eval::Registrar registrar(
    "room",
    "real footage in the loop: the real editor and workers over video files (each at its own "
    "frame rate), scored against hand labels of the target's head",
    [](CLI::App& app) -> roomcast::eval::Runner {
      auto opt = std::make_shared<Options>();
      app.footer(
          "Labels (--labels, JSON): {\"clip\": ..., \"target\": ..., \"fps\": 60, \"cameras\": "
          "{\"cam01\": {\"width\": 1080, \"height\": 1920, \"frames\": [{\"frame\": 0, "
          "\"visible\": true, \"x\": 512, \"y\": 400.5, \"hx\": 30, \"hy\": 38}, {\"frame\": 1, "
          "\"visible\": false}, ...]}}}. frame: the video's frame index from 0; x, y: the head "
          "centre, hx, hy: the head ellipse's half axes, in that video's pixels; visible: false "
          "when the head is not in the image. Only labelled frames are scored (every n-th frame "
          "is fine). A calibration whose size differs from its video by at most 2 % per axis is "
          "taken as a centred crop; more is refused. See tests/eval/README.md.");
      app.add_option("--config", opt->config, "room file (cameras with calibration files)")
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--videos", opt->videos,
                     "CAMERA=PATH per camera (the room's cameras without a video are left out)")
          ->required()
          ->expected(1, -1);
      app.add_option("--labels", opt->labels, "hand labels of the target's head (JSON)")
          ->check(CLI::ExistingFile);
      app.add_option("--enrol", opt->enrol,
                     "CAMERA@FRAME: enrol the target's front model from the label of that frame "
                     "(as roomcast-enroll --frame --ellipse); default: the room's tracker.models");
      app.add_flag("--json", opt->json_out, "one JSON object on stdout");
      app.add_flag("--no-hints", opt->no_hints, "epipolar hints off (epipolar.enabled: false)");
      app.add_flag("--realtime", opt->realtime,
                   "pace the videos on the wall clock (as live; a slow machine makes frames "
                   "late) instead of the default lockstep on the videos' frame times");
      app.add_option("--static-px", opt->static_px,
                     "without labels: a lock whose estimate stays within this many px ...")
          ->check(CLI::Range(0.0, 1000.0))
          ->capture_default_str();
      app.add_option("--static-s", opt->static_s, "... for longer than this is a static-spot lock")
          ->check(CLI::Range(0.0, 3600.0))
          ->capture_default_str();
      app.add_option("--reacquire-hidden-frames", opt->reacquire_hidden_frames,
                     "labelled frames without the head before its return counts as a "
                     "re-acquisition")
          ->check(CLI::Range(1, 100000))
          ->capture_default_str();
      return [opt] { return run(*opt); };
    });

}  // namespace

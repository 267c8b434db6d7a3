#pragma once
// HeadPoseService: the editor's 3-D head pose (server/headpose) on a thread of its own.
// The Direction chooses the two best tracking calibrated cameras, asks their workers for
// head crops (StreamControl.head_crops) and hands every accepted crop to offer(); the
// service pairs the newest crops of the two cameras that were taken within pair_window_ms
// of each other, pastes each into a grey canvas of the calibrated size at its offset,
// acquires the facial model (automatic: face detector, eye/mouth cues; with one frontal view
// and the colour trackers' head centre, monocular) and then tracks it. Results are checked
// (finite, inside the room's bounds, no faster than max_speed_m_s) before they are
// published; rejected ones are counted. snapshot() gives the newest result.
//
// Lifecycle: construct (stores the cameras), start() runs the thread, stop() (also the
// destructor) joins it; stop() is safe twice. Threads: offer(), setPair() and snapshot() may
// be called from any thread and are quick (one mutex, no decoding); everything slow runs on
// the service's thread, never on the caller's (the Asio io thread).

#include <array>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/camera.hpp"
#include "roomcast/common/jpeg_header.hpp"
#include "roomcast/headpose/facial_model.hpp"

namespace roomcast::editor {

struct HeadCrop {
  std::string camera_id;
  std::uint64_t seq = 0;
  std::int64_t capture_time_us = 0;  // editor time
  int offset_x_px = 0, offset_y_px = 0;
  int full_width_px = 0, full_height_px = 0;
  std::shared_ptr<const std::string> jpeg;
  std::optional<cv::Point2d> head_px;  // the colour tracker's estimate of the same frame
  // Every tracking camera's best view (front, side, back) and smoothed front rho in its newest
  // report, by id: what the colour trackers say about the face angle
  // (HeadPoseTracker::hintViews()).
  struct View {
    std::string best_view;
    double front_rho = std::numeric_limits<double>::quiet_NaN();
  };
  std::map<std::string, View> views;
};

// The pair the head pose runs on: the two tracking calibrated cameras with the highest front
// rho (`tracking`: front rho and id of each). A camera of `current` keeps its place while it
// tracks, unless one outside the pair beats the weaker member's front rho by switch_margin (not
// on frame noise: every change means a new facial model). {"", ""} when fewer than two track;
// otherwise sorted by id. The Direction's choice, and roomcast-eval headpose --pair-auto's.
std::array<std::string, 2> chooseHeadPosePair(const std::array<std::string, 2>& current,
                                              std::vector<std::pair<double, std::string>> tracking,
                                              double switch_margin = 0.1);

struct HeadPoseServiceParams {
  double pair_window_ms = 34;    // two crops this close in capture time are one moment
  double max_speed_m_s = 3.0;    // a pose that jumped faster than this is rejected
  double reacquire_after_s = 0;  // lost this long: the facial model is acquired anew (0: at once)
  // Where the colour trackers' centre (the crops' head_px, triangulated) lies from the head
  // centre, in the head frame.
  cv::Vec3d colour_centre_in_head_m = headpose::ModelParams{}.colour_centre_in_head_m;
  cv::Vec3d room_min_m{-1, -1, -0.5}, room_max_m{20, 20, 4};  // plausible head positions
  // A crop's JPEG header declaring more than its camera's size or this many pixels is never
  // decoded (editor.max_image_pixels).
  std::uint64_t max_image_pixels = kDefaultMaxImagePixels;
};

struct HeadPoseCounters {
  std::uint64_t crops = 0;           // offered
  std::uint64_t crops_dropped = 0;   // replaced by a newer crop before the thread took them
  std::uint64_t crops_rejected = 0;  // undecodable, wrong size, off the pair
  // Of those: the JPEG header unreadable or declaring more than the camera's size (never
  // decoded), and the decoder failing (its exception caught).
  std::uint64_t images_rejected = 0;
  std::uint64_t decode_errors = 0;
  std::uint64_t errors = 0;  // pairs whose processing threw (caught; the model acquired anew)
  std::uint64_t pairs = 0;   // time-paired crop sets processed
  std::uint64_t acquisitions = 0, acquisition_failures = 0;
  std::uint64_t reliable = 0, lost = 0;
  std::uint64_t poses_rejected = 0;  // absurd results (not finite, outside the room, too fast)
  std::uint64_t recoveries = 0;
  std::uint64_t pair_changes = 0;
};

struct HeadPoseSnapshot {
  bool has_pose = false;            // at least one reliable pose so far
  bool reliable = false;            // the newest processed pair gave a reliable pose
  std::string status = "no_model";  // no_model, tracking, lost
  double reliability = 0;
  std::string why_lost;  // status lost: why the newest pair gave no reliable pose
  cv::Vec3d position_m{0, 0, 0};
  cv::Vec3d forward{0, 1, 0};
  cv::Vec3d right{1, 0, 0}, up{0, 0, 1};
  double yaw_deg = 0, pitch_deg = 0;
  std::map<std::string, double> face_angle_deg;  // every calibrated camera of the room
  std::array<std::string, 2> pair;
  std::int64_t capture_time_us = 0;  // of the pose's crops (editor time)
  double ms = 0;                     // processing time of the newest pair
  std::string last_error;            // the newest acquisition failure
  HeadPoseCounters counters;
};

class HeadPoseService {
 public:
  // `cameras`: every calibrated camera of the room (ids set).
  HeadPoseService(std::vector<CameraModel> cameras, HeadPoseServiceParams params);
  ~HeadPoseService();
  HeadPoseService(const HeadPoseService&) = delete;
  HeadPoseService& operator=(const HeadPoseService&) = delete;

  void start();
  void stop();

  // The two cameras whose crops are paired (a change restarts acquisition). Empty ids: none.
  void setPair(const std::string& a, const std::string& b);
  std::array<std::string, 2> pair() const;
  // A crop from the network thread; the newest per camera wins.
  void offer(HeadCrop crop);
  HeadPoseSnapshot snapshot() const;

 private:
  struct Impl;
  void run();   // the thread: loop(), started over after an exception (counted, logged)
  void loop();  // until stop()
  // The crop's JPEG, grey, or empty (refused by its header or the decoder failed: counted,
  // logged rate-limited). On the service's thread.
  cv::Mat decodeCrop(const std::string& jpeg, const CameraModel& cam, const std::string& camera_id);

  std::vector<CameraModel> cameras_;
  HeadPoseServiceParams params_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::array<std::string, 2> pair_;
  std::uint64_t pair_generation_ = 0;
  std::map<std::string, HeadCrop> newest_;  // per camera, not yet taken
  HeadPoseSnapshot snapshot_;
  std::unique_ptr<Impl> impl_;  // the thread's own state (tracker, detector)
  std::thread thread_;
};

}  // namespace roomcast::editor

#pragma once
// The camera worker's pipeline, one per camera. Threads:
//  - capture: grabs from the CaptureSource, stamps, and hands the frame to the tracking
//    slot and (only while the editor asks for full frames) the encoder slot; nothing slow
//    runs there. The freshest frame wins: a frame the tracker has not taken is replaced and
//    counted as dropped (a non-live file source instead waits, so analysis is lossless).
//    An offline source is retried every source_retry_s, logged once per outage and reported
//    in CameraStatus.
//  - tracking: owns the Tracker; per frame one TrackReport (to the editor when a session is
//    up, and to --report-file always), a JPEG thumbnail a few times a second while an
//    editor listens; applies WorkerConfig and ReinitHint between frames; answers the
//    editor's ModelSamples from the frame it just tracked.
//  - encoder: full-resolution frames at up to StreamControl's rate, only while asked (the
//    camera's own JPEG bytes for MJPEG sources, no re-encoding).
//  - network: the Uplink's io_context thread (absent with --no-editor).
//  - enrolment (only with auto_enrol_file and no models): tracking::AutoEnroller on the
//    freshest frame; captured models are handed to the tracking thread and saved.
//  - detector (with tracker.detector_rate_hz > 0): tracking::PersonDetector (HOG) around
//    the heads the tracker holds, on a frame the tracking thread hands over at that rate when
//    the detector is idle; the result goes back to the tracker before its next frame (person
//    evidence for a person who has not moved). The tracking thread never waits for it.
// Lifecycle: construct with an opened source, start(), then wait() returns when the source
// ended (every frame processed), duration_s elapsed or requestStop() was called; stop()
// joins everything (the destructor calls it). requestStop() may be called from any thread.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "roomcast/tracking/auto_enrolment.hpp"
#include "roomcast/tracking/tracker.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/frame_slot.hpp"
#include "roomcast/worker/latency_stats.hpp"
#include "roomcast/worker/rate_pacer.hpp"
#include "roomcast/worker/uplink.hpp"

namespace roomcast::worker {

struct WorkerOptions {
  std::string camera_id = "cam";
  std::optional<Uplink::Params> uplink;  // nullopt: standalone (--no-editor)
  std::string report_file;               // JSON lines, one per frame; empty = none
  tracking::Tracker::Params tracker_params;
  std::vector<tracking::TargetModel> local_models;  // --model; the editor's replace them
  // --start-ellipse: where the head is on the first frame. The --model tracker starts
  // around it and measures the background away from it; without it the tracker searches the
  // whole frame, and a head that fills much of the frame raises its own threshold.
  std::optional<tracking::Ellipse> start_ellipse;
  // Automatic enrolment (--auto-enrol FILE): with no target models from --model or the
  // editor, the person is enrolled from this camera — the front model from a detected
  // frontal face, side and back as they turn away (tracking::AutoEnroller). Tracking starts
  // with the front model; each later view joins the tracker at once, and the models are
  // written to this file whenever a view is captured. Empty = off.
  std::string auto_enrol_file;
  // After the front model, side and back are looked for this long, then enrolment ends.
  // Enrolment runs in its own thread on the freshest frame (face detection on the whole
  // frame until the front model exists, then a second tracker with face checks), so the
  // tracking thread's report rate does not depend on it.
  double auto_enrol_views_s = 120.0;
  double source_retry_s = 1.0;
  double duration_s = 0;        // 0 = until the source ends or requestStop()
  std::int64_t max_frames = 0;  // 0 = no limit
  // Used until the editor's WorkerConfig says otherwise.
  int thumbnail_width_px = 320;
  double thumbnail_fps = 4.0;
  int jpeg_quality = 80;
  int report_hypotheses = 5;
};

class Worker {
 public:
  Worker(WorkerOptions options, std::unique_ptr<CaptureSource> source);
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  void start();
  void requestStop();
  void wait();
  void stop();

  // What the run did: counts, CPU per thread, latencies (JSON object).
  std::string summaryJson() const;
  std::uint64_t framesCaptured() const { return frames_captured_.load(); }
  std::uint64_t framesProcessed() const { return frames_processed_.load(); }
  std::uint64_t framesDropped() const { return track_slot_.dropped(); }
  const Uplink* uplink() const { return uplink_.get(); }

 private:
  void captureLoop();
  void trackingLoop();
  void encoderLoop();
  void processFrame(const std::shared_ptr<const Frame>& frame);
  void applyPending();
  void rebuildTracker(const tracking::Tracker::Params& params,
                      std::vector<tracking::TargetModel> models, const std::string& origin);
  void sendThumbnail(const Frame& frame, std::int64_t editor_capture_us);
  // A full-resolution JPEG of the square around the tracked head (FRAME_KIND_HEAD_CROP).
  void sendHeadCrop(const Frame& frame, const v1::TrackReport& report,
                    std::int64_t editor_capture_us);
  // The editor's ModelSamples, answered from this frame (takeModelSample) and sent back.
  void answerModelSamples(const Frame& frame);
  void enrolmentLoop();
  void applyEnrolled();
  v1::CameraStatus cameraStatus() const;
  void noteSourceChange();
  v1::WorkerHello hello() const;

  WorkerOptions options_;
  std::unique_ptr<CaptureSource> source_;
  SourceInfo info_;
  std::unique_ptr<Uplink> uplink_;
  LatestFrameSlot track_slot_, full_slot_;
  std::thread capture_thread_, tracking_thread_, encoder_thread_, enrolment_thread_,
      detector_thread_;
  std::atomic<bool> stop_{false}, started_{false}, finished_{false};
  std::mutex wait_mutex_;
  std::condition_variable wait_cv_;
  std::mutex stop_mutex_;  // the capture thread's retry sleep
  std::condition_variable stop_cv_;
  std::int64_t start_mono_us_ = 0;
  double start_cpu_s_ = 0;
  std::atomic<std::int64_t> end_mono_us_{0};
  std::atomic<double> end_cpu_s_{0};

  // Capture thread state shared with the status snapshot.
  std::atomic<std::uint64_t> frames_captured_{0}, frames_processed_{0};
  std::atomic<double> measured_fps_{0};
  mutable std::mutex status_mutex_;
  SourceState source_state_ = SourceState::Online;
  std::string source_reason_;

  // Editor requests, handed from the network thread to the tracking/encoder threads.
  std::mutex pending_mutex_;
  std::optional<v1::WorkerConfig> pending_config_;
  std::optional<v1::ReinitHint> pending_hint_;
  std::vector<v1::ModelSample> pending_samples_;  // at most 8, the oldest dropped
  std::atomic<bool> full_frames_{false};
  std::atomic<double> full_max_fps_{0};
  std::atomic<int> full_quality_{0};
  // Head crops (StreamControl.head_crops): the tracking thread cuts and sends them.
  std::atomic<bool> head_crops_{false};
  std::atomic<double> head_crop_fps_{0}, head_crop_scale_{2.0};

  // Tracking thread state.
  std::unique_ptr<tracking::Tracker> tracker_;
  // The geometry cue from the editor's WorkerConfig (calibration + where a head can be),
  // given to every tracker built; nullopt without a calibration that fits the source.
  std::optional<tracking::GeometryPrior> geometry_;
  tracking::Tracker::Params active_params_;  // --room's, or the editor's once it sends some
  bool editor_models_ = false;               // the editor's target models are in use
  bool warned_threshold_ = false;            // the unreachable-threshold warning was logged
  std::vector<tracking::TargetModel> enrolled_models_;  // in use when the editor has none

  // Enrolment thread state, and what it hands to the tracking thread.
  std::unique_ptr<tracking::AutoEnroller> enroller_;
  LatestFrameSlot enrol_slot_;
  std::atomic<bool> enrolling_{false};
  std::mutex enrol_mutex_;
  std::optional<std::vector<tracking::TargetModel>> enrolled_pending_;
  std::optional<tracking::Ellipse> enrolled_head_;          // where the newest view was
  std::optional<tracking::Tracker::Params> enrol_restart_;  // the editor changed the layout
  std::atomic<std::uint64_t> views_enrolled_{0}, enrolment_frames_{0};
  int thumbnail_width_px_, jpeg_quality_, report_hypotheses_;
  double thumbnail_fps_;
  RatePacer thumbnail_pacer_, head_crop_pacer_;
  std::ofstream report_out_;
  std::atomic<std::uint64_t> thumbnails_encoded_{0}, full_frames_encoded_{0}, hints_applied_{0},
      head_crops_encoded_{0}, model_samples_answered_{0};

  // Detector thread state: one job at a time, handed over by the tracking thread when the
  // detector is idle and due; the result handed back.
  struct DetectJob {
    std::shared_ptr<const Frame> frame;
    std::vector<tracking::Ellipse> heads;
    double time_s = 0;
    tracking::Tracker::Params params;
  };
  void detectorLoop();
  bool hintOutsideImage(const v1::ReinitHint& hint);
  std::atomic<std::uint64_t> hints_outside_image_{0};
  void postDetection(const std::shared_ptr<const Frame>& frame, const tracking::TrackResult& result,
                     double time_s);
  std::mutex detect_mutex_;
  std::condition_variable detect_cv_;
  std::optional<DetectJob> detect_job_;
  std::optional<tracking::PersonDetections> detect_done_;
  bool detect_busy_ = false;  // a job is posted or running (detect_mutex_)
  RatePacer detect_pacer_;    // tracking thread
  std::atomic<std::uint64_t> detector_runs_{0}, detector_found_{0}, detector_skipped_busy_{0};
  LatencyStats detect_ms_x1000_;

  LatencyStats latency_sent_, latency_written_, update_ms_x1000_, update_cpu_us_;
  std::atomic<double> cpu_capture_s_{0}, cpu_tracking_s_{0}, cpu_encoder_s_{0}, cpu_enrolment_s_{0},
      cpu_detector_s_{0};
};

}  // namespace roomcast::worker

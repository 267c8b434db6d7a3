#pragma once
// Programme: turns the on-air camera's full frames into the edited stream. Frames are
// passed through as the worker's JPEG bytes (the camera's own bytes for an MJPEG camera),
// paced to output.programme_fps; with output.reframe the picture is cropped and zoomed
// around the tracked head (Reframer) and re-encoded. Measures capture -> out latency.
//
// Reframing decodes and encodes a JPEG per frame (milliseconds, tens of them for a large
// frame), so it runs on a thread of the programme's own, never on the caller's (the io
// thread): offer() decides the pacing and the crop (from the frame's size, which the
// registry checked against its JPEG header) and hands the frame to that thread, the newest
// frame winning when it is still busy (the older one is counted as skipped); the thread
// decodes, cuts, encodes and delivers every programme frame in order through `deliver`.
// Without reframing, offer() returns the frame at once (passthrough, no thread).
//
// Lifecycle: construct with the output section; offer() every full frame of the on-air
// camera, from one thread (the owner's); stop() (also the destructor) stops the reframe
// thread, dropping a frame not yet delivered. The counters and the latency may be read from the
// owner's thread while the reframe thread delivers (they have their own lock); `deliver` runs on
// the reframe thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "roomcast/common/jpeg_header.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/editor/camera_registry.hpp"
#include "roomcast/editor/reframer.hpp"

namespace roomcast::editor {

struct ProgrammeFrame {
  std::shared_ptr<const std::string> jpeg;
  std::string camera_id;
  std::uint64_t seq = 0;  // the camera's frame number
  std::int64_t capture_time_us = 0;
  bool reframed = false;
  // Reframed frames: the pixels the JPEG was encoded from (BGR), so that the H.264 encode of
  // the programme does not decode again what the reframe thread decoded. Null otherwise.
  std::shared_ptr<const cv::Mat> pixels;
};

class Programme {
 public:
  // Sends a programme frame out (from the reframe thread); returns when it left the editor
  // (editor time). `offered_us` is the `now_us` it was offered at.
  using Deliver = std::function<std::int64_t(const ProgrammeFrame&, std::int64_t offered_us)>;

  // `max_image_pixels`: a frame to reframe whose JPEG header declares more is not decoded.
  // `deliver`: where reframed programme frames go (output.reframe only; without one they are
  // counted and dropped).
  explicit Programme(const OutputSection& output,
                     std::uint64_t max_image_pixels = kDefaultMaxImagePixels, Deliver deliver = {});
  ~Programme();  // stop()
  Programme(const Programme&) = delete;
  Programme& operator=(const Programme&) = delete;

  // A full frame of the on-air camera; `head` is its tracker's estimate for that frame,
  // if tracking. Returns the programme frame to send out (then call noteSent), or nullopt
  // when the frame is skipped (pacing) or, with reframing, handed to the reframe thread.
  std::optional<ProgrammeFrame> offer(const std::string& camera_id, const JpegFrame& frame,
                                      const std::optional<cv::Rect2d>& head, std::int64_t now_us);

  // Stops the reframe thread (a frame not yet delivered is dropped): `deliver` is not called
  // once it returns. Safe twice.
  void stop();

  // Latency bookkeeping: a frame left the editor at `out_us` (editor time).
  void noteSent(const ProgrammeFrame& frame, std::int64_t out_us);
  // Percentile (0..100) of capture -> out latency over the recent frames, ms; -1 if none.
  double latencyMsPercentile(double p) const;
  std::uint64_t framesOut() const;
  std::uint64_t framesSkipped() const;
  // Frames to reframe that did not decode (refused by their header, another size than the
  // frame says, or the decoder failed: skipped, logged one line per hundred).
  std::uint64_t framesUndecodable() const;
  std::optional<std::int64_t> lastOutUs() const;

 private:
  struct Job {
    ProgrammeFrame frame;
    cv::Size size;
    cv::Rect2d crop;
    bool whole = false;
    std::int64_t offered_us = 0;
  };
  void runReframe();
  std::optional<ProgrammeFrame> reframe(const Job& job);

  OutputSection output_;
  std::uint64_t max_image_pixels_;
  Deliver deliver_;
  // The owner's thread only.
  std::int64_t next_due_us_ = 0;
  std::string last_camera_;
  Reframer reframer_;
  // Shared with the reframe thread.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Job> pending_;
  bool stopping_ = false;
  std::optional<std::int64_t> last_out_us_;
  std::deque<double> latency_ms_;  // recent, newest last
  std::uint64_t frames_out_ = 0, frames_skipped_ = 0, frames_undecodable_ = 0;
  std::thread thread_;  // output.reframe only
};

}  // namespace roomcast::editor

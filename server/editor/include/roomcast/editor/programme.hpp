#pragma once
// Programme: turns the on-air camera's full frames into the edited stream. Frames are
// passed through as the worker's JPEG bytes (the camera's own bytes for an MJPEG camera),
// paced to output.programme_fps; with output.reframe the picture is cropped and zoomed
// around the tracked head (Reframer) and re-encoded. Measures capture -> out latency.
//
// Lifecycle: construct with the output section; offer() every full frame of the on-air
// camera. Pure computation apart from JPEG coding; not thread-safe (one owner).

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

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
};

class Programme {
 public:
  // `max_image_pixels`: a frame to reframe whose JPEG header declares more is not decoded.
  explicit Programme(const OutputSection& output,
                     std::uint64_t max_image_pixels = kDefaultMaxImagePixels);

  // A full frame of the on-air camera; `head` is its tracker's estimate for that frame,
  // if tracking. Returns the programme frame to send out, or nullopt when the frame is
  // skipped (pacing) or could not be decoded for reframing.
  std::optional<ProgrammeFrame> offer(const std::string& camera_id, const JpegFrame& frame,
                                      const std::optional<cv::Rect2d>& head, std::int64_t now_us);

  // Latency bookkeeping: a frame left the editor at `out_us` (editor time).
  void noteSent(const ProgrammeFrame& frame, std::int64_t out_us);
  // Percentile (0..100) of capture -> out latency over the recent frames, ms; -1 if none.
  double latencyMsPercentile(double p) const;
  std::uint64_t framesOut() const { return frames_out_; }
  std::uint64_t framesSkipped() const { return frames_skipped_; }
  // Frames to reframe that did not decode (refused by their header, or the decoder failed:
  // skipped, logged one line per hundred).
  std::uint64_t framesUndecodable() const { return frames_undecodable_; }
  std::optional<std::int64_t> lastOutUs() const { return last_out_us_; }

 private:
  OutputSection output_;
  std::int64_t next_due_us_ = 0;
  std::string last_camera_;
  std::optional<std::int64_t> last_out_us_;
  Reframer reframer_;
  std::deque<double> latency_ms_;  // recent, newest last
  std::uint64_t max_image_pixels_;
  std::uint64_t frames_out_ = 0, frames_skipped_ = 0, frames_undecodable_ = 0;
};

}  // namespace roomcast::editor

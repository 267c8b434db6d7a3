#pragma once
// Recorder: writes a FrameHub stream (the programme) to segmented MJPEG AVI files in the
// recording directory, `segment_s` of capture time each, the JPEG bytes as published (no
// re-encoding). A segment is written as NAME.avi.part and renamed to NAME.avi once closed
// (index written, fsynced), so killing the editor loses at most the open segment and every
// *.avi plays. Timing follows capture time: a frame that arrives late is stood in for by
// repeating the previous one (up to max_gap_s, longer pauses are cut out), extra frames
// within one frame period are dropped, so a segment lasts as long as the time it covers.
// A new segment also starts when the frame size changes (cameras of different sizes).
// It is a consumer of the stream like a viewer (so the editor produces the programme while
// recording) with its own bounded queue on its own thread: the freshest frames win.
// Lifecycle: construct (stores options), start() creates the directory, subscribes and
// starts the thread (returns -errno), stop() closes the open segment and joins (safe
// twice; the destructor calls it). stats() and appendMetrics() from any thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "roomcast/common/room_config.hpp"
#include "roomcast/http/frame_hub.hpp"
#include "roomcast/http/prometheus_text.hpp"

namespace roomcast::recording {

using http::Frame;
using http::FrameHub;
using http::PrometheusText;

class Recorder {
 public:
  struct Options {
    std::string dir = "recordings";
    double segment_s = 60.0;
    double fps = 30.0;  // the nominal programme rate (AVI is constant-rate)
    std::string stream = http::kProgrammeStream;
    std::string prefix = "programme";  // file names: PREFIX-YYYYmmdd-HHMMSS-NNNN.avi
    std::size_t queue_frames = 8;      // frames waiting for the disk; older ones are dropped
    double max_gap_s = 2.0;            // longer pauses are not filled with repeated frames
  };
  // recording.dir, recording.segment_s, output.programme_fps.
  static Options optionsFrom(const RoomConfig& room);

  struct Stats {
    std::uint64_t segments_closed = 0;
    std::uint64_t frames_written = 0;   // chunks written, repeats included
    std::uint64_t frames_repeated = 0;  // stand-ins for late frames
    std::uint64_t frames_dropped = 0;   // queue overflow or more than the nominal rate
    std::uint64_t bytes_written = 0;
    std::uint64_t errors = 0;
    bool recording = false;       // a segment is open
    std::string current_segment;  // its final name (without .part)
    std::string last_closed_segment;
  };

  Recorder(Options options, FrameHub& hub);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  int start();
  void stop();
  Stats stats() const;
  void appendMetrics(PrometheusText& text) const;

 private:
  void run();
  void write(const Frame& frame);
  int openSegment(const Frame& frame, int width, int height);
  void closeSegment();

  Options options_;
  FrameHub& hub_;
  std::unique_ptr<FrameHub::Subscription> subscription_;
  std::thread thread_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Frame> queue_;
  bool stopping_ = false;
  Stats stats_;

  // Recorder thread only.
  struct Segment;
  std::unique_ptr<Segment> segment_;
  std::uint32_t segment_counter_ = 0;
  std::int64_t retry_after_us_ = 0;
  bool open_failing_ = false;
};

}  // namespace roomcast::recording

#pragma once
// ProgrammeEncoder: the one H.264 encode of the programme, on its own thread, at a constant
// frame rate (output.programme_fps) whatever the cameras deliver. The programme's frames are
// offered from the thread that makes them (the io thread, or the programme's reframe thread,
// which hands over the pixels it already decoded, so nothing is decoded twice); the freshest
// offered frame wins. At every tick of its own clock the thread takes the newest frame
// (decoding its JPEG when no pixels came with it, fitting it to the output size when a cut
// changed the source's size), or repeats the last one across a gap, encodes it and hands the
// packet to every sink. When encoding falls behind the clock, the ticks it missed are dropped
// (and counted), never queued: the stream stays in real time.
//
// The output size is output.h264's width_px x height_px, else the first frame's (rounded
// down to even). A frame of another size is scaled to fit inside it, the rest black.
//
// Lifecycle: construct (stores options), addSink() (before start; the sinks outlive the
// thread), start() starts the thread, stop() joins it (safe twice; the destructor calls it).
// offer(), requestKeyFrame(), stats() from any thread; sinks are called on the encoder's
// thread and must not block (they queue).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/output/h264_encoder.hpp"

namespace roomcast::output {

// A consumer of the encoded programme (a publisher, a recorder).
class PacketSink {
 public:
  virtual ~PacketSink() = default;
  // The stream (size, rate, extradata), before its first packet and again when it changes.
  virtual void onStream(const StreamInfo& info) = 0;
  virtual void onPacket(const std::shared_ptr<const EncodedPacket>& packet) = 0;
};

// Ticks of a constant-rate clock: tick n is due at start + n * period. When the caller comes
// back late by a whole period or more, the ticks it missed are skipped, not caught up.
// Pure arithmetic; one thread.
class FramePacer {
 public:
  FramePacer(std::int64_t start_us, double fps);
  std::int64_t dueUs() const;  // when the next tick is due
  std::int64_t tick() const { return tick_; }
  // The caller is at `now_us` (>= dueUs()): returns how many ticks were missed and moves the
  // next tick to the current one. Call next() after serving it.
  std::uint64_t catchUp(std::int64_t now_us);
  void next() { ++tick_; }

 private:
  std::int64_t start_us_;
  double period_us_;
  std::int64_t tick_ = 0;
};

// Fits `image` into a `size` canvas: scaled with its aspect ratio kept, centred, black bars.
cv::Mat fitToSize(const cv::Mat& image, cv::Size size);

class ProgrammeEncoder {
 public:
  struct Options {
    H264Section h264;
    double fps = 30.0;
    std::uint64_t max_image_pixels = kDefaultMaxImagePixels;
    std::function<std::int64_t()> wall_clock;  // editor wall time, us (empty: the system's)
  };
  // output.h264, output.programme_fps, editor.max_image_pixels.
  static Options optionsFrom(const RoomConfig& room);

  struct Stats {
    bool open = false;  // the encoder is open (after the first frame)
    int width = 0, height = 0;
    std::uint64_t frames_in = 0;        // frames offered
    std::uint64_t frames_replaced = 0;  // offered frames a newer one replaced before a tick
    std::uint64_t frames_encoded = 0;   // ticks encoded (new and repeated frames)
    std::uint64_t frames_repeated = 0;  // of them, the last frame again (a gap)
    std::uint64_t frames_scaled = 0;    // new frames fitted to the output size
    std::uint64_t ticks_dropped = 0;    // ticks missed because encoding fell behind
    std::uint64_t key_frames = 0;
    std::uint64_t bytes = 0;   // H.264 bytes produced
    std::uint64_t errors = 0;  // undecodable frames, encoder errors
    std::string last_error;
    double encode_ms_p50 = -1, encode_ms_p99 = -1;    // convert + encode per tick
    double latency_ms_p50 = -1, latency_ms_p99 = -1;  // capture -> packet to the sinks
  };

  explicit ProgrammeEncoder(Options options);
  ~ProgrammeEncoder();
  ProgrammeEncoder(const ProgrammeEncoder&) = delete;
  ProgrammeEncoder& operator=(const ProgrammeEncoder&) = delete;

  void addSink(PacketSink* sink);
  void start();
  void stop();

  // A programme frame: its JPEG bytes, and the pixels when the caller decoded them already
  // (reframing; BGR, any size). Never blocks on the encoder.
  void offer(std::shared_ptr<const std::string> jpeg, std::shared_ptr<const cv::Mat> pixels,
             std::int64_t capture_time_us);
  // The next tick is encoded as a key frame (a publisher that just connected asks for one).
  void requestKeyFrame() { key_requested_ = true; }

  // One tick (the thread calls it when due; tests call it directly without start()):
  // encodes the newest frame or repeats the last, hands the packets to the sinks. `pts`
  // is the tick's number, `wall_us` the editor's wall time (for the latency).
  void encodeTick(std::int64_t pts, std::int64_t wall_us);
  // Counts ticks that encoding missed (the thread's pacing).
  void noteTicksDropped(std::uint64_t n);

  Stats stats() const;

 private:
  struct Pending {
    std::shared_ptr<const std::string> jpeg;
    std::shared_ptr<const cv::Mat> pixels;
    std::int64_t capture_time_us = 0;
  };
  void run();
  bool openEncoder(cv::Size source);
  void fail(const std::string& what);

  Options options_;
  std::vector<PacketSink*> sinks_;
  std::thread thread_;
  std::atomic<bool> key_requested_{false};

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::optional<Pending> pending_;
  Stats stats_;
  std::deque<double> encode_ms_, latency_ms_;

  // Encoder thread only.
  H264Encoder encoder_;
  bool encoder_failed_ = false;
  cv::Mat last_;  // the last frame encoded, output size
};

}  // namespace roomcast::output

#pragma once
// The capture interface every source implements (V4L2 camera, video file, synthetic
// classroom), in libcamera's shape: the constructor only stores the parsed URI; open()
// talks to the device/file and validates it (returns 0 or -errno, the reason in
// offlineReason()); close() is safe to call twice; the destructor calls close(). grab()
// waits for the next image and returns it stamped, or nullptr with the state telling why
// (Offline with a reason, or Ended for a file that is done). A source is used by one
// thread at a time (the capture thread); frames it returns may outlive that call and are
// safe to share between threads.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "roomcast/worker/frame.hpp"
#include "roomcast/worker/source_uri.hpp"

namespace roomcast::worker {

enum class SourceState {
  Closed,   // not opened yet, or closed
  Online,   // delivering frames
  Offline,  // failed: no device, no signal, no data (see offlineReason())
  Ended,    // a file source that reached its end (no loop)
};

std::string_view sourceStateName(SourceState state);

struct SourceInfo {
  std::string uri;
  int width_px = 0;
  int height_px = 0;
  double fps = 0;                 // nominal rate
  bool live = true;               // paced by a clock (camera, realtime file, synthetic):
                                  // old frames are dropped; a non-live file is read as
                                  // fast as it is consumed, losslessly
  bool jpeg_passthrough = false;  // delivers JPEG bytes that go to the editor unchanged
  bool has_pan_tilt = false;
};

class CaptureSource {
 public:
  virtual ~CaptureSource() = default;

  virtual int open() = 0;
  virtual void close() = 0;
  // Waits up to `timeout` for the next frame. nullptr: timeout (state stays Online), or
  // state() became Offline / Ended.
  virtual std::shared_ptr<Frame> grab(std::chrono::milliseconds timeout) = 0;

  virtual SourceState state() const = 0;
  virtual std::string offlineReason() const = 0;
  // Valid after a successful open().
  virtual SourceInfo info() const = 0;
};

// Builds the source a URI names (`v4l2:`, `file:`, `synthetic:`). Returns nullptr with a
// one-line `error` for an unknown scheme or bad parameters; does not open anything.
std::unique_ptr<CaptureSource> createCaptureSource(const std::string& uri_text, std::string& error);

}  // namespace roomcast::worker

#pragma once
// Where the handheld's frames come from. A source URI names the kind and its options:
//   file:PATH[?loop=1&realtime=1]            a video or image sequence (OpenCV VideoCapture)
//   v4l2:/dev/videoN[?width=W&height=H&fps=F] a camera through OpenCV's V4L2 backend
//   synthetic:[?trajectory=circle|line|rotate|still&speed_px=4&radius_px=40&rotation_deg=0
//              &width=320&height=240&fps=30&frames=0&noise=2&seed=1&texture=PATH&realtime=1]
//                                            a textured plane moved along a known trajectory
// Lifecycle: makeFrameSource() parses the URI, open() acquires the device or file (and may be
// called again after close()), read() blocks until the next frame (paced to the frame rate
// for files and synthetic sources unless realtime=0), close() is idempotent. One thread uses
// a source.
#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

namespace roomcast::handheld {

struct SourceFrame {
  cv::Mat gray;                 // CV_8UC1
  std::int64_t index = 0;       // frame number from 0
  std::int64_t capture_us = 0;  // wall clock of the capture, microseconds
  // Known motion since the previous frame (synthetic sources only): image motion of the
  // frame centre in pixels and rotation in radians, angles from +x towards +y.
  bool has_truth = false;
  double true_dx = 0.0, true_dy = 0.0, true_dtheta = 0.0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Returns false with a reason ("no such device", ...) when the source cannot start.
  virtual bool open(std::string& error) = 0;
  // Returns false at the end of the stream or on a device error (see lastError()).
  virtual bool read(SourceFrame& frame) = 0;
  virtual void close() = 0;
  virtual cv::Size size() const = 0;
  virtual double fps() const = 0;
  virtual const std::string& uri() const = 0;
  virtual std::string lastError() const { return {}; }
};

// Parses `uri`; returns nullptr and sets `error` for an unknown scheme or a bad option.
std::unique_ptr<FrameSource> makeFrameSource(const std::string& uri, std::string& error);

}  // namespace roomcast::handheld

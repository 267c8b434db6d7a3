#pragma once
// CaptureSource: frames from OpenCV VideoCapture, for `file:` (a video file or an image
// sequence pattern, paced to its frame rate, optionally looped) and `v4l2:` (a camera through
// OpenCV's V4L2 backend, paced by the camera). Frames are converted to gray.
#include <chrono>
#include <string>

#include <opencv2/videoio.hpp>

#include "roomcast/handheld/frame_source.hpp"

namespace roomcast::handheld {

struct CaptureParams {
  bool v4l2 = false;
  std::string path;  // file path or /dev/videoN
  int width_px = 0;  // requested (v4l2), 0 = the device's default
  int height_px = 0;
  double fps = 0.0;      // requested (v4l2) or override (file), 0 = the stream's own
  bool loop = false;     // file: start again at the end
  bool realtime = true;  // file: pace to the frame rate
};

class CaptureSource : public FrameSource {
 public:
  CaptureSource(std::string uri, CaptureParams params);
  ~CaptureSource() override { close(); }
  CaptureSource(const CaptureSource&) = delete;
  CaptureSource& operator=(const CaptureSource&) = delete;

  bool open(std::string& error) override;
  bool read(SourceFrame& frame) override;
  void close() override;
  cv::Size size() const override { return size_; }
  double fps() const override { return fps_; }
  const std::string& uri() const override { return uri_; }
  std::string lastError() const override { return last_error_; }

 private:
  std::string uri_;
  CaptureParams params_;
  cv::VideoCapture cap_;
  cv::Mat bgr_;
  cv::Size size_;
  double fps_ = 30.0;
  long index_ = 0;
  std::string last_error_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace roomcast::handheld

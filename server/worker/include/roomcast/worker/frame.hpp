#pragma once
// One captured image as it travels through the worker: stamped by the capture thread, then
// shared (std::shared_ptr<const Frame>) by the tracking thread and the full-frame encoder.
// A frame either owns a BGR image (file, synthetic) or borrows the bytes of a driver buffer
// (V4L2 MJPEG or YUYV): the buffer goes back to the driver when the last reference drops,
// through the release callback (the µStreamer pattern). bgr() converts lazily, once, on
// whichever thread asks first; every method may be called from any thread.

#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

namespace roomcast::worker {

enum class PixelFormat { Bgr, Yuyv, Mjpeg };

std::string_view pixelFormatName(PixelFormat format);

class Frame {
 public:
  // A frame that owns its BGR image.
  Frame(cv::Mat bgr);
  // A frame that borrows `bytes` (valid until `release` runs, from the destructor).
  Frame(PixelFormat format, int width, int height, std::span<const std::uint8_t> bytes,
        std::function<void()> release);
  ~Frame();
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;

  std::uint64_t seq = 0;             // worker frame number, from 0
  std::int64_t capture_mono_us = 0;  // monotonic clock at capture (latency measurements)
  std::int64_t capture_wall_us = 0;  // local wall clock at capture (+ offset = editor time)

  PixelFormat format() const { return format_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // The camera's own JPEG bytes (Mjpeg only; empty otherwise).
  std::string_view jpegBytes() const;
  // The image as BGR (decoded or converted on first use). Empty when the bytes do not
  // decode (a corrupt MJPEG frame): the tracker treats that as an empty frame.
  const cv::Mat& bgr() const;

 private:
  PixelFormat format_;
  int width_ = 0, height_ = 0;
  std::span<const std::uint8_t> bytes_;
  std::function<void()> release_;
  mutable std::once_flag converted_;
  mutable cv::Mat bgr_;
};

}  // namespace roomcast::worker

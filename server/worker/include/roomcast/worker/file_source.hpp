#pragma once
// A video file as a capture source: `file:PATH[?loop=1&realtime=1&fps=F]`, read through
// OpenCV's VideoCapture (anything ffmpeg reads). realtime=1 paces frames at the file's rate
// (a live source: the freshest frame wins); realtime=0 (default) reads as fast as frames are
// consumed and is lossless, which is what offline analysis wants. loop=1 starts again at
// the end; otherwise the source becomes Ended. PATH may be an image sequence pattern
// (`img/%04d.jpg`, numbered from 0 or 1). Lifecycle and threads: as CaptureSource.

#include <optional>
#include <string>

#include <opencv2/videoio.hpp>

#include "roomcast/worker/capture_source.hpp"

namespace roomcast::worker {

class FileSource final : public CaptureSource {
 public:
  struct Params {
    std::string path;
    bool loop = false;
    bool realtime = false;
    double fps = 0;  // 0 = the file's own rate (30 when the file does not say)
  };
  static std::optional<Params> parseParams(SourceUri& uri, std::string& error);

  explicit FileSource(Params params);
  ~FileSource() override;

  int open() override;
  void close() override;
  std::shared_ptr<Frame> grab(std::chrono::milliseconds timeout) override;
  SourceState state() const override { return state_; }
  std::string offlineReason() const override { return reason_; }
  SourceInfo info() const override { return info_; }

 private:
  Params params_;
  cv::VideoCapture capture_;
  SourceState state_ = SourceState::Closed;
  std::string reason_;
  SourceInfo info_;
  std::int64_t start_mono_us_ = 0;
  std::int64_t paced_frames_ = 0;
};

}  // namespace roomcast::worker

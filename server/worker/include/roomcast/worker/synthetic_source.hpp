#pragma once
// The synthetic classroom as a capture source: `synthetic:ROOM.yaml?camera=ID[&seed=S
// &realtime=1&frames=N&epoch_ms=T]`. Renders roomcast::SyntheticScene's view of one camera in
// real time at the scene's frame rate (realtime=0: as fast as consumed, losslessly); frames=N
// ends the source after N frames (0 = endless; the scene's path loops). epoch_ms: the wall
// clock (Unix ms) at which frame 0 is due, so that several sources opened one after another
// show the same moment of the scene at the same time, as the cameras of a room do (default:
// frame 0 is due when the source opens). Rendering is the "sensor"
// here, so it runs on the capture thread. Lifecycle and threads: as CaptureSource.

#include <memory>
#include <optional>
#include <string>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/worker/capture_source.hpp"

namespace roomcast::worker {

class SyntheticSource final : public CaptureSource {
 public:
  struct Params {
    std::string room_file;
    std::string camera_id;
    std::uint64_t seed = 1;
    bool realtime = true;
    std::int64_t frames = 0;
    double epoch_ms = 0;  // 0 = when opened
  };
  static std::optional<Params> parseParams(SourceUri& uri, std::string& error);

  explicit SyntheticSource(Params params);
  ~SyntheticSource() override;

  int open() override;
  void close() override;
  std::shared_ptr<Frame> grab(std::chrono::milliseconds timeout) override;
  // Sets the epoch of an open source (as epoch_ms does): frame 0 is due at `wall_us` on
  // the wall clock. For a program that opens several sources and then starts them together.
  void startAt(std::int64_t wall_us);
  SourceState state() const override { return state_; }
  std::string offlineReason() const override { return reason_; }
  SourceInfo info() const override { return info_; }

 private:
  Params params_;
  std::unique_ptr<SyntheticScene> scene_;
  int camera_index_ = -1;
  SourceState state_ = SourceState::Closed;
  std::string reason_;
  SourceInfo info_;
  std::int64_t next_frame_ = 0;
  std::int64_t start_mono_us_ = 0;
};

}  // namespace roomcast::worker

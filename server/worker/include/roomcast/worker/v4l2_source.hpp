#pragma once
// A V4L2 camera as a capture source: `v4l2:/dev/videoN[?width=&height=&fps=&format=mjpeg|yuyv
// &buffers=&lock=&settle_frames=&pan=&tilt=&no_data_ms=]`. open() negotiates format, size and
// frame rate, allocates mmap buffers and starts streaming; grab() polls, dequeues and hands
// out frames that borrow the driver buffer (MJPEG bytes go to the editor unchanged, decoded
// only for tracking; YUYV is converted on first use); the buffer is requeued on the capture
// thread after the last frame reference drops. Colour tracking needs a stable colour
// response, so once auto exposure and white balance have settled (settle_frames) they are
// locked at their current values when the camera has those controls. Pan/tilt absolute are
// exposed when present. Unplugging (ENODEV), stream errors and silence (no frame for
// no_data_ms) turn the source Offline with a reason; the caller retries open().
// Lifecycle and threads: as CaptureSource (one capture thread).

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/v4l2_device.hpp"

namespace roomcast::worker {

class V4l2Source final : public CaptureSource {
 public:
  struct Params {
    std::string path;
    int width_px = 640;
    int height_px = 480;
    double fps = 30;
    std::string format = "auto";  // "auto" (MJPEG when offered, else YUYV), "mjpeg", "yuyv"
    int buffers = 5;              // tracking, encoder and their slots may each hold one
    bool lock_colour = true;      // lock exposure and white balance after settling
    int settle_frames = 30;
    std::optional<int> pan, tilt;  // V4L2_CID_PAN/TILT_ABSOLUTE (arc seconds)
    int no_data_ms = 2000;
  };
  // Reads Params from a v4l2: URI; nullopt with `error` on bad parameters.
  static std::optional<Params> parseParams(SourceUri& uri, std::string& error);

  V4l2Source(Params params, V4l2Io& io = systemV4l2Io());
  ~V4l2Source() override;

  int open() override;
  void close() override;
  std::shared_ptr<Frame> grab(std::chrono::milliseconds timeout) override;
  SourceState state() const override { return state_; }
  std::string offlineReason() const override { return reason_; }
  SourceInfo info() const override { return info_; }

  // Pan/tilt absolute (clamped to the control's range). -ENOTSUP without the controls.
  int setPanTilt(int pan, int tilt);
  // Which controls were locked (for the log and the tests).
  bool exposureLocked() const { return exposure_locked_; }
  bool whiteBalanceLocked() const { return white_balance_locked_; }
  std::uint64_t corruptFrames() const { return corrupt_frames_; }

 private:
  int fail(int err, const std::string& reason);
  void goOffline(const std::string& reason);
  void lockColour();

  Params params_;
  V4l2Io& io_;
  std::unique_ptr<V4l2Device> device_;
  SourceState state_ = SourceState::Closed;
  std::string reason_;
  SourceInfo info_;
  PixelFormat pixel_format_ = PixelFormat::Mjpeg;
  std::uint64_t frames_ = 0;
  std::uint64_t corrupt_frames_ = 0;
  std::int64_t last_frame_mono_us_ = 0;
  bool lock_pending_ = false;
  bool exposure_locked_ = false;
  bool white_balance_locked_ = false;
};

// Prints every node of `paths` (e.g. /dev/video*): driver, card, formats, sizes, frame
// rates and the controls the worker uses. Returns the number of capture devices found.
int listV4l2Devices(const std::vector<std::string>& paths, std::ostream& out,
                    V4l2Io& io = systemV4l2Io());

}  // namespace roomcast::worker

// The V4L2 source against a fake device behind the V4l2Io seam: negotiation, the buffer
// cycle, MJPEG passthrough, YUYV conversion, controls, errors and unplugging.
#include <sstream>

#include <gtest/gtest.h>

#include "fake_v4l2.hpp"
#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/v4l2_source.hpp"

using roomcast::worker::PixelFormat;
using roomcast::worker::SourceState;
using roomcast::worker::SourceUri;
using roomcast::worker::V4l2Source;
using namespace std::chrono_literals;

namespace {

V4l2Source::Params params(const std::string& uri_text) {
  std::string error;
  auto uri = SourceUri::parse(uri_text, error);
  EXPECT_TRUE(uri) << error;
  auto p = V4l2Source::parseParams(*uri, error);
  EXPECT_TRUE(p) << error;
  return p ? *p : V4l2Source::Params{};
}

std::shared_ptr<roomcast::worker::Frame> grabOne(V4l2Source& s) {
  for (int i = 0; i < 20; ++i) {
    if (auto f = s.grab(10ms)) return f;
  }
  return nullptr;
}

}  // namespace

TEST(V4l2Source, PrefersMjpegAndForwardsTheCamerasBytes) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0"), dev);
  ASSERT_EQ(src.open(), 0) << src.offlineReason();
  EXPECT_EQ(src.state(), SourceState::Online);
  const auto info = src.info();
  EXPECT_TRUE(info.jpeg_passthrough);
  EXPECT_EQ(info.width_px, 640);
  EXPECT_EQ(info.height_px, 480);
  EXPECT_DOUBLE_EQ(info.fps, 30);
  auto frame = grabOne(src);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->format(), PixelFormat::Mjpeg);
  EXPECT_EQ(std::string(frame->jpegBytes()), dev.last_jpeg);  // unchanged bytes
  const cv::Mat& bgr = frame->bgr();
  ASSERT_EQ(bgr.size(), cv::Size(640, 480));
  EXPECT_NEAR(bgr.at<cv::Vec3b>(470, 630)[0], 200, 6);  // decoded for tracking
  EXPECT_GT(frame->capture_mono_us, 0);
  EXPECT_LE(frame->capture_mono_us, roomcast::monotonicUs());  // the driver's stamp is used
}

TEST(V4l2Source, NegotiatesNearestSizeAndRate) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0?width=1200&height=700&fps=14&format=yuyv"), dev);
  ASSERT_EQ(src.open(), 0) << src.offlineReason();
  EXPECT_EQ(src.info().width_px, 1280);
  EXPECT_EQ(src.info().height_px, 720);
  EXPECT_DOUBLE_EQ(src.info().fps, 15);
  EXPECT_FALSE(src.info().jpeg_passthrough);
}

TEST(V4l2Source, ConvertsYuyvToBgr) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0?format=yuyv&width=320&height=240"), dev);
  ASSERT_EQ(src.open(), 0) << src.offlineReason();
  auto frame = grabOne(src);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->format(), PixelFormat::Yuyv);
  EXPECT_TRUE(frame->jpegBytes().empty());
  const cv::Mat& bgr = frame->bgr();
  ASSERT_EQ(bgr.size(), cv::Size(320, 240));
  const auto px = bgr.at<cv::Vec3b>(100, 100);  // Y = U = V = 128: mid grey
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], 128, 4);
}

TEST(V4l2Source, RequeuesABufferOnlyWhenItsLastFrameIsDropped) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0?buffers=3"), dev);
  ASSERT_EQ(src.open(), 0);
  ASSERT_EQ(dev.buffersNow(), 3u);
  std::vector<std::shared_ptr<roomcast::worker::Frame>> held;
  for (int i = 0; i < 3; ++i) {
    auto f = grabOne(src);
    ASSERT_TRUE(f) << i;
    held.push_back(f);
  }
  EXPECT_EQ(dev.queuedNow(), 0u);
  EXPECT_FALSE(src.grab(5ms));                  // every buffer is lent out: nothing to capture into
  EXPECT_EQ(src.state(), SourceState::Online);  // ... which is not an error
  auto copy = held[1];
  held[1].reset();
  EXPECT_FALSE(src.grab(5ms));  // a second reference still holds the buffer
  copy.reset();
  auto next = grabOne(src);  // requeued on the capture thread, then filled again
  ASSERT_TRUE(next);
  EXPECT_EQ(dev.qbufs, 4);
  held.clear();
  next.reset();
  EXPECT_TRUE(grabOne(src));
}

TEST(V4l2Source, MissingDeviceIsOfflineWithAReason) {
  fake::FakeV4l2 dev;
  dev.present = false;
  V4l2Source src(params("v4l2:/dev/video0"), dev);
  EXPECT_EQ(src.open(), -ENOENT);
  EXPECT_EQ(src.state(), SourceState::Offline);
  EXPECT_EQ(src.offlineReason(), "no device: /dev/video0");
  EXPECT_EQ(dev.open_fds, 0);
}

TEST(V4l2Source, RejectsANodeThatCannotCapture) {
  fake::FakeV4l2 dev;
  dev.capture_capable = false;
  V4l2Source src(params("v4l2:/dev/video0"), dev);
  EXPECT_LT(src.open(), 0);
  EXPECT_NE(src.offlineReason().find("cannot capture video"), std::string::npos)
      << src.offlineReason();
  EXPECT_EQ(dev.open_fds, 0);
}

TEST(V4l2Source, ExplainsAFormatTheCameraDoesNotOffer) {
  fake::FakeV4l2 dev;
  dev.formats = {V4L2_PIX_FMT_YUYV};
  V4l2Source src(params("v4l2:/dev/video0?format=mjpeg"), dev);
  EXPECT_LT(src.open(), 0);
  EXPECT_NE(src.offlineReason().find("does not offer MJPG (it offers YUYV)"), std::string::npos)
      << src.offlineReason();
  dev.formats = {V4L2_PIX_FMT_NV12};
  V4l2Source any(params("v4l2:/dev/video0"), dev);
  EXPECT_LT(any.open(), 0);
  EXPECT_NE(any.offlineReason().find("neither MJPEG nor YUYV"), std::string::npos)
      << any.offlineReason();
}

TEST(V4l2Source, UnplugTurnsOfflineAndFramesInFlightStayValid) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0"), dev);
  ASSERT_EQ(src.open(), 0);
  auto held = grabOne(src);
  ASSERT_TRUE(held);
  const std::string bytes(held->jpegBytes());
  dev.present = false;  // unplugged
  EXPECT_FALSE(src.grab(10ms));
  EXPECT_EQ(src.state(), SourceState::Offline);
  EXPECT_NE(src.offlineReason().find("unplugged"), std::string::npos) << src.offlineReason();
  EXPECT_EQ(dev.open_fds, 0);
  EXPECT_EQ(std::string(held->jpegBytes()), bytes);  // still mapped
  const int munmaps_before = dev.munmaps;
  held.reset();  // the last reference unmaps
  EXPECT_GT(dev.munmaps, munmaps_before);
  EXPECT_LT(src.open(), 0);  // still unplugged
  dev.present = true;        // plugged back in
  ASSERT_EQ(src.open(), 0) << src.offlineReason();
  EXPECT_TRUE(grabOne(src));
}

TEST(V4l2Source, SilenceBecomesNoData) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0?no_data_ms=100"), dev);
  ASSERT_EQ(src.open(), 0);
  dev.stalled = true;
  for (int i = 0; i < 100 && src.state() == SourceState::Online; ++i) src.grab(10ms);
  EXPECT_EQ(src.state(), SourceState::Offline);
  EXPECT_NE(src.offlineReason().find("no data"), std::string::npos) << src.offlineReason();
}

TEST(V4l2Source, SkipsAndRequeuesDamagedBuffers) {
  fake::FakeV4l2 dev;
  V4l2Source src(params("v4l2:/dev/video0?buffers=2"), dev);
  ASSERT_EQ(src.open(), 0);
  dev.next_error_flag = true;
  std::shared_ptr<roomcast::worker::Frame> f;
  for (int i = 0; i < 10 && !f; ++i) f = src.grab(10ms);
  ASSERT_TRUE(f);
  EXPECT_EQ(src.corruptFrames(), 1u);
  EXPECT_EQ(src.state(), SourceState::Online);
}

TEST(V4l2Source, LocksExposureAndWhiteBalanceAfterSettling) {
  fake::FakeV4l2 dev;
  dev.addControl(V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", 0, 3, V4L2_EXPOSURE_APERTURE_PRIORITY,
                 V4L2_CTRL_TYPE_MENU);
  dev.addControl(V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure", 3, 2047, 250);
  dev.addControl(V4L2_CID_AUTO_WHITE_BALANCE, "White Balance Auto", 0, 1, 1,
                 V4L2_CTRL_TYPE_BOOLEAN);
  dev.addControl(V4L2_CID_WHITE_BALANCE_TEMPERATURE, "White Balance Temperature", 2800, 6500, 4600);
  dev.values[V4L2_CID_EXPOSURE_ABSOLUTE] = 333;  // where the auto loop settled
  dev.values[V4L2_CID_WHITE_BALANCE_TEMPERATURE] = 5100;
  V4l2Source src(params("v4l2:/dev/video0?settle_frames=3"), dev);
  ASSERT_EQ(src.open(), 0);
  std::vector<std::shared_ptr<roomcast::worker::Frame>> keep;
  for (int i = 0; i < 2; ++i) grabOne(src);
  EXPECT_FALSE(src.exposureLocked());
  EXPECT_EQ(dev.values[V4L2_CID_EXPOSURE_AUTO], V4L2_EXPOSURE_APERTURE_PRIORITY);
  grabOne(src);
  EXPECT_TRUE(src.exposureLocked());
  EXPECT_TRUE(src.whiteBalanceLocked());
  EXPECT_EQ(dev.values[V4L2_CID_EXPOSURE_AUTO], V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(dev.values[V4L2_CID_AUTO_WHITE_BALANCE], 0);
  EXPECT_EQ(dev.values[V4L2_CID_EXPOSURE_ABSOLUTE], 333);
  EXPECT_EQ(dev.values[V4L2_CID_WHITE_BALANCE_TEMPERATURE], 5100);
}

TEST(V4l2Source, LockIsSkippedWithoutControlsOrWhenDisabled) {
  fake::FakeV4l2 dev;
  V4l2Source bare(params("v4l2:/dev/video0?settle_frames=0"), dev);
  ASSERT_EQ(bare.open(), 0);
  grabOne(bare);
  EXPECT_FALSE(bare.exposureLocked());
  bare.close();
  dev.addControl(V4L2_CID_AUTO_WHITE_BALANCE, "White Balance Auto", 0, 1, 1,
                 V4L2_CTRL_TYPE_BOOLEAN);
  V4l2Source off(params("v4l2:/dev/video0?lock=0&settle_frames=0"), dev);
  ASSERT_EQ(off.open(), 0);
  grabOne(off);
  EXPECT_FALSE(off.whiteBalanceLocked());
  EXPECT_EQ(dev.values[V4L2_CID_AUTO_WHITE_BALANCE], 1);
}

TEST(V4l2Source, ExposesPanTiltWhenPresent) {
  fake::FakeV4l2 dev;
  V4l2Source plain(params("v4l2:/dev/video0"), dev);
  ASSERT_EQ(plain.open(), 0);
  EXPECT_FALSE(plain.info().has_pan_tilt);
  EXPECT_EQ(plain.setPanTilt(0, 0), -ENOTSUP);
  plain.close();
  dev.addControl(V4L2_CID_PAN_ABSOLUTE, "Pan, Absolute", -36000, 36000, 0);
  dev.addControl(V4L2_CID_TILT_ABSOLUTE, "Tilt, Absolute", -18000, 18000, 0);
  V4l2Source ptz(params("v4l2:/dev/video0?pan=3600&tilt=-99999"), dev);
  ASSERT_EQ(ptz.open(), 0);
  EXPECT_TRUE(ptz.info().has_pan_tilt);
  EXPECT_EQ(dev.values[V4L2_CID_PAN_ABSOLUTE], 3600);
  EXPECT_EQ(dev.values[V4L2_CID_TILT_ABSOLUTE], -18000);  // clamped to the range
  EXPECT_EQ(ptz.setPanTilt(-100, 200), 0);
  EXPECT_EQ(dev.values[V4L2_CID_PAN_ABSOLUTE], -100);
}

TEST(V4l2Source, CloseIsIdempotentAndStopsStreaming) {
  fake::FakeV4l2 dev;
  {
    V4l2Source src(params("v4l2:/dev/video0"), dev);
    ASSERT_EQ(src.open(), 0);
    grabOne(src);
    src.close();
    src.close();
    EXPECT_EQ(dev.streamoffs, 1);
    EXPECT_EQ(dev.open_fds, 0);
    ASSERT_EQ(src.open(), 0);
  }  // the destructor closes
  EXPECT_EQ(dev.open_fds, 0);
  EXPECT_EQ(dev.streamoffs, 2);
}

TEST(V4l2Source, ListsDevicesFormatsAndSizes) {
  fake::FakeV4l2 dev;
  dev.addControl(V4L2_CID_PAN_ABSOLUTE, "Pan, Absolute", -36000, 36000, 0);
  std::ostringstream out;
  EXPECT_EQ(roomcast::worker::listV4l2Devices({"/dev/video0", "/dev/video1"}, out, dev), 1);
  const std::string text = out.str();
  EXPECT_NE(text.find("/dev/video0: Fake Camera (driver fakecam"), std::string::npos) << text;
  EXPECT_NE(text.find("MJPG (Motion-JPEG)"), std::string::npos) << text;
  EXPECT_NE(text.find("1280x720 @ 30 15 fps"), std::string::npos) << text;
  EXPECT_NE(text.find("pan absolute [-36000..36000]"), std::string::npos) << text;
  EXPECT_NE(text.find("/dev/video1: No such file or directory"), std::string::npos) << text;
}

TEST(CaptureSourceFactory, RejectsUnknownSchemesAndBadParameters) {
  std::string error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("rtsp://cam", error));
  EXPECT_NE(error.find("unknown scheme 'rtsp'"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("/dev/video0", error));
  EXPECT_NE(error.find("no scheme"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("v4l2:/dev/video0?width=wide", error));
  EXPECT_NE(error.find("width=wide"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("v4l2:/dev/video0?format=h264", error));
  EXPECT_NE(error.find("format=h264"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("v4l2:/dev/video0?widht=640", error));
  EXPECT_NE(error.find("unknown parameter 'widht'"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("synthetic:room.yaml", error));
  EXPECT_NE(error.find("camera=ID is required"), std::string::npos) << error;
  EXPECT_FALSE(roomcast::worker::createCaptureSource("file:clip.avi?loop=maybe", error));
  EXPECT_NE(error.find("loop=maybe"), std::string::npos) << error;
  EXPECT_TRUE(
      roomcast::worker::createCaptureSource("v4l2:/dev/video0?width=320&height=240&fps=15", error))
      << error;
}

// The pieces of the frame pipeline that need no network: the freshest-frame slot, the rate
// pacer, frames that borrow driver buffers, latency statistics and the file source.
#include <cmath>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/worker/capture_source.hpp"
#include "roomcast/worker/file_source.hpp"
#include "roomcast/worker/frame_slot.hpp"
#include "roomcast/worker/latency_stats.hpp"
#include "roomcast/worker/rate_pacer.hpp"

using namespace roomcast::worker;
using namespace std::chrono_literals;

namespace {

std::shared_ptr<const Frame> frameNo(std::uint64_t seq) {
  auto f = std::make_shared<Frame>(cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(0)));
  f->seq = seq;
  return f;
}

std::string writeClip(const std::string& name, int frames) {
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(160, 120));
  if (!w.isOpened()) return "";
  for (int i = 0; i < frames; ++i)
    w.write(cv::Mat(120, 160, CV_8UC3, cv::Scalar(i * 8 % 256, 100, 50)));
  return path;
}

}  // namespace

TEST(LatestFrameSlot, TheFreshestFrameWinsAndOlderOnesAreCounted) {
  LatestFrameSlot slot;
  for (std::uint64_t i = 0; i < 5; ++i) slot.put(frameNo(i));
  auto f = slot.take(0ms);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->seq, 4u);
  EXPECT_EQ(slot.dropped(), 4u);
  EXPECT_FALSE(slot.take(1ms));
}

TEST(LatestFrameSlot, LosslessModeWaitsForTheConsumer) {
  LatestFrameSlot slot;
  std::vector<std::uint64_t> seen;
  std::thread consumer([&] {
    while (auto f = slot.take(500ms)) {
      seen.push_back(f->seq);
      std::this_thread::sleep_for(1ms);  // a slow consumer
    }
  });
  for (std::uint64_t i = 0; i < 20; ++i) ASSERT_TRUE(slot.put(frameNo(i), true));
  slot.close();
  consumer.join();
  ASSERT_EQ(seen.size(), 20u);
  for (std::uint64_t i = 0; i < 20; ++i) EXPECT_EQ(seen[i], i);
  EXPECT_EQ(slot.dropped(), 0u);
}

TEST(LatestFrameSlot, CloseWakesAWaitingProducerAndConsumer) {
  LatestFrameSlot slot;
  slot.put(frameNo(0));
  std::thread producer([&] { EXPECT_FALSE(slot.put(frameNo(1), true)); });
  std::this_thread::sleep_for(20ms);
  slot.close();
  producer.join();
  EXPECT_TRUE(slot.take(0ms));  // the pending frame is still handed out
  EXPECT_FALSE(slot.take(1000ms));
}

TEST(Frame, ABorrowedBufferIsReleasedByTheLastReference) {
  std::vector<std::uint8_t> bytes(8 * 4 * 2, 128);
  int released = 0;
  auto f = std::make_shared<Frame>(PixelFormat::Yuyv, 8, 4, bytes, [&] { ++released; });
  auto copy = f;
  f.reset();
  EXPECT_EQ(released, 0);
  EXPECT_EQ(copy->bgr().size(), cv::Size(8, 4));
  copy.reset();
  EXPECT_EQ(released, 1);
}

TEST(Frame, CorruptJpegGivesAnEmptyImage) {
  std::vector<std::uint8_t> bytes{0xff, 0xd8, 0x00, 0x01, 0x02, 0x03};
  Frame f(PixelFormat::Mjpeg, 64, 48, bytes, nullptr);
  EXPECT_TRUE(f.bgr().empty());
  EXPECT_EQ(f.jpegBytes().size(), bytes.size());
}

TEST(LatencyStats, Percentiles) {
  LatencyStats s;
  for (int i = 1; i <= 100; ++i) s.add(i);
  EXPECT_EQ(s.count(), 100u);
  EXPECT_NEAR(s.percentileUs(50), 50.5, 1e-9);
  EXPECT_NEAR(s.percentileUs(99), 99.01, 1e-9);
  EXPECT_NEAR(s.meanUs(), 50.5, 1e-9);
  LatencyStats bounded(10);
  for (int i = 0; i < 1000; ++i) bounded.add(7);
  EXPECT_EQ(bounded.count(), 1000u);
  EXPECT_EQ(bounded.percentileUs(50), 7);
}

TEST(FileSource, ReadsEveryFrameThenEnds) {
  const std::string clip = writeClip("roomcast_worker_clip.avi", 12);
  if (clip.empty()) GTEST_SKIP() << "no MJPG writer";
  std::string error;
  auto src = createCaptureSource("file:" + clip, error);
  ASSERT_TRUE(src) << error;
  ASSERT_EQ(src->open(), 0) << src->offlineReason();
  EXPECT_FALSE(src->info().live);
  EXPECT_EQ(src->info().width_px, 160);
  EXPECT_NEAR(src->info().fps, 25, 0.01);
  int n = 0;
  while (src->grab(100ms)) ++n;
  EXPECT_EQ(n, 12);
  EXPECT_EQ(src->state(), SourceState::Ended);
}

TEST(FileSource, LoopsAndPacesInRealTime) {
  const std::string clip = writeClip("roomcast_worker_loop.avi", 3);
  if (clip.empty()) GTEST_SKIP() << "no MJPG writer";
  std::string error;
  auto src = createCaptureSource("file:" + clip + "?loop=1&realtime=1", error);
  ASSERT_TRUE(src) << error;
  ASSERT_EQ(src->open(), 0);
  EXPECT_TRUE(src->info().live);
  int n = 0;
  for (int i = 0; i < 200 && n < 7; ++i) n += src->grab(100ms) != nullptr;
  EXPECT_EQ(n, 7);  // past the end of a 3-frame file
  EXPECT_EQ(src->state(), SourceState::Online);
}

TEST(FileSource, MissingFileIsAClearError) {
  std::string error;
  auto src = createCaptureSource("file:/nonexistent/clip.avi", error);
  ASSERT_TRUE(src);
  EXPECT_LT(src->open(), 0);
  EXPECT_EQ(src->offlineReason(), "no such file: /nonexistent/clip.avi");
}

TEST(SyntheticSource, RendersTheRoomsCamera) {
  std::string error;
  auto src =
      createCaptureSource(std::string("synthetic:") + ROOMCAST_SOURCE_DIR +
                              "/config/classroom.yaml?camera=cam2&seed=3&realtime=0&frames=2",
                          error);
  ASSERT_TRUE(src) << error;
  ASSERT_EQ(src->open(), 0) << src->offlineReason();
  EXPECT_EQ(src->info().width_px, 640);
  EXPECT_EQ(src->info().height_px, 480);
  EXPECT_DOUBLE_EQ(src->info().fps, 30);
  auto a = src->grab(1000ms);
  auto b = src->grab(1000ms);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->bgr().size(), cv::Size(640, 480));
  EXPECT_FALSE(src->grab(1000ms));
  EXPECT_EQ(src->state(), SourceState::Ended);
  auto unknown = createCaptureSource(
      std::string("synthetic:") + ROOMCAST_SOURCE_DIR + "/config/classroom.yaml?camera=cam9",
      error);
  ASSERT_TRUE(unknown);
  EXPECT_LT(unknown->open(), 0);
  EXPECT_NE(unknown->offlineReason().find("camera 'cam9' is not in"), std::string::npos);
}

namespace {

// Frames captured at `fps` with +-jitter_us (alternating) for `seconds`; how many the pacer
// keeps at `asked` per second.
int keptFrames(RatePacer& pacer, double fps, std::int64_t jitter_us, double seconds, double asked,
               std::int64_t start_us = 0) {
  int kept = 0;
  const auto n = static_cast<int>(fps * seconds);
  for (int i = 0; i < n; ++i) {
    const std::int64_t t =
        start_us + static_cast<std::int64_t>(i * 1e6 / fps) + (i % 2 ? jitter_us : -jitter_us);
    kept += pacer.due(t, asked);
  }
  return kept;
}

}  // namespace

TEST(RatePacer, ThinsAFasterCameraToTheAskedRateOnAverage) {
  RatePacer p;
  // 30 fps asked 4 per s for 10 s: 40 (a period after the last kept frame would give 37-38).
  EXPECT_NEAR(keptFrames(p, 30, 0, 10, 4), 40, 1);
  RatePacer q;
  EXPECT_NEAR(keptFrames(q, 30, 0, 10, 15), 150, 1);
}

TEST(RatePacer, KeepsEveryFrameOfACameraAtTheAskedRateDespiteJitter) {
  RatePacer p;
  EXPECT_EQ(keptFrames(p, 15, 4000, 10, 15), 150);  // +-4 ms on a 66.7 ms period
  RatePacer q;
  EXPECT_EQ(keptFrames(q, 10, 4000, 10, 15), 100);  // a slower camera: every frame
}

TEST(RatePacer, NoLimitAndRateChanges) {
  RatePacer p;
  EXPECT_EQ(keptFrames(p, 30, 0, 2, 0), 60);  // 0: every frame
  EXPECT_EQ(keptFrames(p, 30, 0, 2, std::nan("")), 60);
  // The rate changes mid-stream (the editor's StreamControl): the new one holds at once.
  RatePacer q;
  const int first = keptFrames(q, 30, 0, 5, 10);
  const int second = keptFrames(q, 30, 0, 5, 2, 5'000'000);
  EXPECT_NEAR(first, 50, 1);
  EXPECT_NEAR(second, 10, 1);
}

TEST(RatePacer, AGapDoesNotBurst) {
  // Two seconds without frames (a pause, a session down): the schedule restarts at the next
  // frame, it does not let frames through back to back to catch up.
  RatePacer p;
  keptFrames(p, 30, 0, 1, 5);
  const int after = keptFrames(p, 30, 0, 1, 5, 3'000'000);
  EXPECT_NEAR(after, 5, 1);
  // and the first frame after the gap is due
  RatePacer q;
  q.due(0, 5);
  EXPECT_TRUE(q.due(10'000'000, 5));
  EXPECT_FALSE(q.due(10'033'000, 5));
}

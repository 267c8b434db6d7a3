#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include <opencv2/videoio.hpp>

#include "roomcast/common/image_codec.hpp"
#include "roomcast/recording/recorder.hpp"

using namespace roomcast::recording;
namespace fs = std::filesystem;

namespace {

std::shared_ptr<const std::string> jpeg(int width, int height) {
  return std::make_shared<const std::string>(
      roomcast::encodeJpeg(cv::Mat(height, width, CV_8UC3, cv::Scalar(30, 90, 200)), 70));
}

std::vector<fs::path> files(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ext) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

int frameCount(const fs::path& path) {
  cv::VideoCapture capture(path.string());
  if (!capture.isOpened()) return -1;
  int n = 0;
  cv::Mat frame;
  while (capture.read(frame)) ++n;
  return n;
}

struct RecorderTest : ::testing::Test {
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("roomcast_recorder_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    options.dir = dir.string();
    options.segment_s = 1.0;
    options.fps = 10.0;
    options.queue_frames = 1000;  // the test publishes faster than real time
  }
  void TearDown() override { fs::remove_all(dir); }
  // Stops the recorder once it has taken every frame (frames are timed by capture time,
  // so the test needs no real-time pacing).
  void finish(Recorder& recorder, std::uint64_t published) {
    for (int i = 0; i < 2000; ++i) {
      const auto s = recorder.stats();
      if (s.frames_written - s.frames_repeated + s.frames_dropped >= published) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    recorder.stop();
  }
  fs::path dir;
  Recorder::Options options;
  FrameHub hub;
};

}  // namespace

TEST_F(RecorderTest, SplitsIntoSegmentsOfCaptureTime) {
  Recorder recorder(options, hub);
  ASSERT_EQ(recorder.start(), 0);
  EXPECT_EQ(hub.consumers("programme"), 1);  // recording is a reason to produce frames
  const auto frame = jpeg(80, 60);
  const std::int64_t t0 = 1'700'000'000'000'000;
  for (int i = 0; i < 25; ++i) hub.publish("programme", frame, t0 + i * 100'000);
  finish(recorder, 25);
  EXPECT_EQ(hub.consumers("programme"), 0);
  const auto segments = files(dir, ".avi");
  ASSERT_EQ(segments.size(), 3u);
  EXPECT_TRUE(files(dir, ".part").empty());
  EXPECT_EQ(frameCount(segments[0]), 10);
  EXPECT_EQ(frameCount(segments[1]), 10);
  EXPECT_EQ(frameCount(segments[2]), 5);
  EXPECT_EQ(recorder.stats().segments_closed, 3u);
}

TEST_F(RecorderTest, RepeatsTheLastFrameOverAShortGapAndDropsExtraFrames) {
  options.segment_s = 10.0;
  Recorder recorder(options, hub);
  ASSERT_EQ(recorder.start(), 0);
  const auto frame = jpeg(80, 60);
  const std::int64_t t0 = 1'700'000'000'000'000;
  hub.publish("programme", frame, t0);
  hub.publish("programme", frame, t0 + 20'000);  // within the same 100 ms period: dropped
  hub.publish("programme", frame, t0 + 100'000);
  hub.publish("programme", frame, t0 + 500'000);  // 3 periods missing: repeated
  finish(recorder, 4);
  const auto s = recorder.stats();
  EXPECT_EQ(s.frames_dropped, 1u);
  EXPECT_EQ(s.frames_repeated, 3u);
  EXPECT_EQ(s.frames_written, 6u);
  const auto segments = files(dir, ".avi");
  ASSERT_EQ(segments.size(), 1u);
  EXPECT_EQ(frameCount(segments[0]), 6);
}

TEST_F(RecorderTest, ANewFrameSizeStartsANewSegment) {
  options.segment_s = 10.0;
  Recorder recorder(options, hub);
  ASSERT_EQ(recorder.start(), 0);
  const std::int64_t t0 = 1'700'000'000'000'000;
  hub.publish("programme", jpeg(80, 60), t0);
  hub.publish("programme", jpeg(80, 60), t0 + 100'000);
  hub.publish("programme", jpeg(64, 48), t0 + 200'000);
  finish(recorder, 3);
  const auto segments = files(dir, ".avi");
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(frameCount(segments[0]), 2);
  EXPECT_EQ(frameCount(segments[1]), 1);
  PrometheusText text;
  recorder.appendMetrics(text);
  EXPECT_NE(text.str().find("roomcast_recording_segments_total 2\n"), std::string::npos);
}

TEST_F(RecorderTest, UnwritableDirectoryIsAnError) {
  options.dir = "/proc/roomcast_cannot_create_this";
  Recorder recorder(options, hub);
  EXPECT_LT(recorder.start(), 0);
}

// Programme: passthrough at once without reframing; with output.reframe the decode, crop and
// encode run on the programme's own thread, never on the caller's (the editor's io thread),
// and a frame whose JPEG header declares more than max_image_pixels is never decoded there.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "fake_jpeg.hpp"
#include "roomcast/common/image_codec.hpp"
#include "roomcast/editor/programme.hpp"

using namespace roomcast;
using namespace roomcast::editor;

namespace {

struct Delivered {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<ProgrammeFrame> frames;
  std::vector<std::thread::id> threads;

  Programme::Deliver deliver() {
    return [this](const ProgrammeFrame& f, std::int64_t offered_us) {
      {
        std::lock_guard lock(mutex);
        frames.push_back(f);
        threads.push_back(std::this_thread::get_id());
      }
      cv.notify_all();
      return offered_us + 1000;
    };
  }
  // Waits for the n-th delivery (the reframe thread runs on its own).
  bool waitFor(std::size_t n) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(20), [&] { return frames.size() >= n; });
  }
};

JpegFrame frame(std::uint64_t seq, std::string jpeg, int w = 640, int h = 480) {
  JpegFrame f;
  f.jpeg = std::make_shared<const std::string>(std::move(jpeg));
  f.seq = seq;
  f.capture_time_us = 1'000'000 + static_cast<std::int64_t>(seq) * 33'333;
  f.width_px = w;
  f.height_px = h;
  return f;
}

std::string picture() {
  cv::Mat img(480, 640, CV_8UC3);
  cv::randu(img, 0, 255);
  return encodeJpeg(img, 80);
}

OutputSection output(bool reframe) {
  OutputSection o;
  o.programme_fps = 30;
  o.reframe = reframe;
  o.reframe_zoom = 2.0;
  return o;
}

const cv::Rect2d kHead(300, 150, 40, 50);

}  // namespace

TEST(Programme, WithoutReframingTheCamerasBytesGoOutAtOnce) {
  Delivered d;
  Programme p(output(false), kDefaultMaxImagePixels, d.deliver());
  const JpegFrame f = frame(1, picture());
  const auto out = p.offer("cam1", f, kHead, f.capture_time_us + 2000);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->jpeg, f.jpeg);
  EXPECT_FALSE(out->reframed);
  EXPECT_TRUE(d.frames.empty());
}

TEST(Programme, ReframingRunsOnItsOwnThreadNotTheCallers) {
  Delivered d;
  Programme p(output(true), kDefaultMaxImagePixels, d.deliver());
  const JpegFrame f = frame(1, picture());
  EXPECT_FALSE(p.offer("cam1", f, kHead, f.capture_time_us + 2000));  // handed over
  ASSERT_TRUE(d.waitFor(1));
  std::lock_guard lock(d.mutex);
  EXPECT_NE(d.threads[0], std::this_thread::get_id());
  EXPECT_TRUE(d.frames[0].reframed);
  EXPECT_NE(d.frames[0].jpeg, f.jpeg);
  const cv::Mat img = decodeJpeg(*d.frames[0].jpeg);
  EXPECT_EQ(img.size(), cv::Size(640, 480));  // cut around the head, scaled back
  EXPECT_EQ(d.frames[0].seq, 1u);
  // Counted right after `deliver` returned, on the reframe thread.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (p.framesOut() == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(p.framesOut(), 1u);
  EXPECT_NEAR(p.latencyMsPercentile(50), 3.0, 1e-9);  // offered 2 ms after capture, out 1 ms on
}

TEST(Programme, ReframedFramesCarryThePixelsTheirJpegWasMadeFrom) {
  // The H.264 encode takes these instead of decoding the programme's JPEG again.
  Delivered d;
  Programme p(output(true), kDefaultMaxImagePixels, d.deliver());
  const JpegFrame f = frame(1, picture());
  p.offer("cam1", f, kHead, f.capture_time_us + 2000);
  ASSERT_TRUE(d.waitFor(1));
  std::lock_guard lock(d.mutex);
  ASSERT_TRUE(d.frames[0].pixels);
  EXPECT_EQ(d.frames[0].pixels->size(), cv::Size(640, 480));
  EXPECT_EQ(d.frames[0].pixels->type(), CV_8UC3);
  // The JPEG is an encode of exactly these pixels.
  cv::Mat diff;
  cv::absdiff(decodeJpeg(*d.frames[0].jpeg), *d.frames[0].pixels, diff);
  EXPECT_LT(cv::mean(diff)[0], 12.0);
  // Passthrough frames carry none (nothing was decoded).
  Programme q(output(false), kDefaultMaxImagePixels, d.deliver());
  EXPECT_FALSE(q.offer("cam1", f, kHead, f.capture_time_us + 2000)->pixels);
}

TEST(Programme, AFrameDeclaringMoreThanMaxImagePixelsIsNotDecodedForReframing) {
  Delivered d;
  Programme p(output(true), kDefaultMaxImagePixels, d.deliver());
  const JpegFrame huge = frame(1, fake::jpeg(60000, 60000));
  EXPECT_FALSE(p.offer("cam1", huge, kHead, huge.capture_time_us + 2000));
  // Refused by its header on the reframe thread (waited for: it runs on its own).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (p.framesUndecodable() == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(p.framesUndecodable(), 1u);
  // The thread lives on: the next good frame goes out.
  const JpegFrame good = frame(2, picture());
  EXPECT_FALSE(p.offer("cam1", good, kHead, good.capture_time_us + 2000));
  ASSERT_TRUE(d.waitFor(1));
  std::lock_guard lock(d.mutex);
  EXPECT_EQ(d.frames.size(), 1u);
  EXPECT_EQ(d.frames[0].seq, 2u);
  EXPECT_EQ(p.framesUndecodable(), 1u);
}

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/common/image_codec.hpp"
#include "roomcast/recording/avi_mjpeg_writer.hpp"

using roomcast::recording::AviMjpegWriter;
using roomcast::recording::jpegSize;

namespace fs = std::filesystem;

namespace {

std::string testJpeg(int width, int height, int value) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(value, 255 - value, 128));
  cv::circle(image, {width / 2, height / 2}, height / 4, cv::Scalar(255, 255, 255), -1);
  return roomcast::encodeJpeg(image, 80);
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::uint32_t le32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}

fs::path tempDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("roomcast_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST(JpegSize, ReadsTheFrameSize) {
  const auto size = jpegSize(testJpeg(64, 48, 10));
  EXPECT_EQ(size.width, 64);
  EXPECT_EQ(size.height, 48);
  EXPECT_EQ(jpegSize("not a jpeg").width, 0);
  EXPECT_EQ(jpegSize(std::string("\xFF\xD8\xFF", 3)).width, 0);
}

TEST(AviMjpegWriter, ClosedFileIsCompleteAndReadable) {
  const auto dir = tempDir("avi");
  const auto path = dir / "clip.avi";
  AviMjpegWriter writer;
  ASSERT_EQ(writer.open(path.string(), 96, 64, 25.0), 0);
  for (int i = 0; i < 12; ++i) ASSERT_EQ(writer.writeFrame(testJpeg(96, 64, i * 20)), 0);
  EXPECT_EQ(writer.frames(), 12u);
  ASSERT_EQ(writer.close(), 0);
  EXPECT_EQ(writer.close(), 0);  // twice is fine

  const std::string file = readFile(path);
  ASSERT_GT(file.size(), 224u);
  EXPECT_EQ(file.substr(0, 4), "RIFF");
  EXPECT_EQ(le32(file, 4), file.size() - 8);
  EXPECT_EQ(file.substr(8, 4), "AVI ");
  EXPECT_EQ(le32(file, 48), 12u);   // avih.dwTotalFrames
  EXPECT_EQ(le32(file, 140), 12u);  // strh.dwLength
  const std::size_t idx = file.rfind("idx1");
  ASSERT_NE(idx, std::string::npos);
  EXPECT_EQ(le32(file, idx + 4), 12u * 16u);

  cv::VideoCapture capture(path.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)), 96);
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 25.0, 0.01);
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.rows, 64);
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  fs::remove_all(dir);
}

TEST(AviMjpegWriter, RefusesBadArguments) {
  AviMjpegWriter writer;
  EXPECT_LT(writer.writeFrame("x"), 0);
  EXPECT_LT(writer.open("/nonexistent_dir_roomcast/x.avi", 10, 10, 30), 0);
  EXPECT_LT(writer.open("/tmp/x.avi", 0, 10, 30), 0);
}

#include "roomcast/worker/frame.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace roomcast::worker {

std::string_view pixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::Bgr:
      return "bgr";
    case PixelFormat::Yuyv:
      return "yuyv";
    case PixelFormat::Mjpeg:
      return "mjpeg";
  }
  return "?";
}

Frame::Frame(cv::Mat bgr)
    : format_(PixelFormat::Bgr), width_(bgr.cols), height_(bgr.rows), bgr_(std::move(bgr)) {
  std::call_once(converted_, [] {});
}

Frame::Frame(PixelFormat format, int width, int height, std::span<const std::uint8_t> bytes,
             std::function<void()> release)
    : format_(format),
      width_(width),
      height_(height),
      bytes_(bytes),
      release_(std::move(release)) {}

Frame::~Frame() {
  if (release_) release_();
}

std::string_view Frame::jpegBytes() const {
  if (format_ != PixelFormat::Mjpeg) return {};
  return {reinterpret_cast<const char*>(bytes_.data()), bytes_.size()};
}

const cv::Mat& Frame::bgr() const {
  std::call_once(converted_, [this] {
    try {
      if (format_ == PixelFormat::Mjpeg) {
        if (bytes_.size() < 4) return;
        const cv::Mat raw(1, static_cast<int>(bytes_.size()), CV_8UC1,
                          const_cast<std::uint8_t*>(bytes_.data()));
        cv::Mat decoded = cv::imdecode(raw, cv::IMREAD_COLOR);
        // A decoder may return another size than negotiated for a damaged frame: drop it.
        if (!decoded.empty() && decoded.cols == width_ && decoded.rows == height_)
          bgr_ = std::move(decoded);
      } else if (format_ == PixelFormat::Yuyv) {
        if (bytes_.size() < static_cast<std::size_t>(width_) * height_ * 2) return;
        const cv::Mat yuyv(height_, width_, CV_8UC2, const_cast<std::uint8_t*>(bytes_.data()));
        cv::cvtColor(yuyv, bgr_, cv::COLOR_YUV2BGR_YUYV);
      }
    } catch (const cv::Exception&) {
      bgr_.release();
    }
  });
  return bgr_;
}

}  // namespace roomcast::worker

#include "roomcast/common/image_codec.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace roomcast {

std::string encodeJpeg(const cv::Mat& bgr, int quality) {
  if (bgr.empty()) return {};
  std::vector<std::uint8_t> buf;
  const std::vector<int> params{cv::IMWRITE_JPEG_QUALITY, quality};
  try {
    if (!cv::imencode(".jpg", bgr, buf, params)) return {};
  } catch (const cv::Exception&) {
    return {};
  }
  return std::string(buf.begin(), buf.end());
}

cv::Mat decodeJpeg(const std::string& bytes, std::uint64_t max_pixels, std::string* why) {
  if (auto err = checkJpegSize(bytes, 0, 0, max_pixels); !err.empty()) {
    if (why) *why = std::move(err);
    return {};
  }
  try {
    cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
    cv::Mat out = cv::imdecode(raw, cv::IMREAD_COLOR);
    if (out.empty() && why) *why = "the JPEG decoder failed";
    return out;
  } catch (const std::exception& e) {  // cv::Exception, std::bad_alloc
    if (why) {
      *why = std::string("the JPEG decoder failed: ") + e.what();
      for (char& c : *why)
        if (c == '\n' || c == '\r') c = ' ';  // OpenCV's texts span lines; a log line does not
    }
    return {};
  }
}

cv::Mat resizeToWidth(const cv::Mat& image, int width) {
  if (image.empty() || image.cols <= width || width <= 0) return image;
  const int height = std::max(1, image.rows * width / image.cols);
  cv::Mat out;
  cv::resize(image, out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace roomcast

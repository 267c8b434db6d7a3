#pragma once
// Test images for the motion engine's unit tests: procedural textures, exact shifts, and the
// Debian opencv-doc sample images (tests using those skip when the package is absent), made
// with OpenCV and handed to the engine through its adapter (roomcast/motion/opencv.hpp).
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <random>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roomcast/motion/grey_image.hpp"
#include "roomcast/motion/opencv.hpp"

namespace roomcast::motion {
// GoogleTest prints a vector of a failed expectation with this (found by ADL).
inline std::ostream& operator<<(std::ostream& os, Point p) {
  return os << "(" << p.x << ", " << p.y << ")";
}
}  // namespace roomcast::motion

namespace roomcast::motion::test {

inline const char* kOpencvData = "/usr/share/doc/opencv-doc/examples/data";

// Smoothed uniform noise stretched to the full 8-bit range: a "textured plane".
inline cv::Mat texture(cv::Size size, std::uint32_t seed, double blur_sigma = 1.5) {
  cv::Mat noise(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  if (blur_sigma > 0) cv::GaussianBlur(noise, noise, cv::Size(), blur_sigma);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  noise.convertTo(out, CV_8U);
  return out;
}

// Exact integer translation: out(x) = in(x - d); pixels shifted in from outside reflect.
inline cv::Mat shifted(const cv::Mat& in, cv::Point d) {
  cv::Mat padded, out;
  const int p = std::max(std::abs(d.x), std::abs(d.y)) + 1;
  cv::copyMakeBorder(in, padded, p, p, p, p, cv::BORDER_REFLECT101);
  padded(cv::Rect(p - d.x, p - d.y, in.cols, in.rows)).copyTo(out);
  return out;
}

// Content moved by `d` (sub-pixel) and rotated by `angle_deg` about `centre`.
inline cv::Mat warped(const cv::Mat& in, cv::Point2d d, double angle_deg, cv::Point2d centre) {
  // getRotationMatrix2D turns counter-clockwise on screen for positive angles; our angles
  // go from +x towards +y (clockwise on screen), hence the minus.
  cv::Mat m = cv::getRotationMatrix2D(centre, -angle_deg, 1.0);
  m.at<double>(0, 2) += d.x;
  m.at<double>(1, 2) += d.y;
  cv::Mat out;
  cv::warpAffine(in, out, m, in.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT101);
  return out;
}

// A Debian sample image as gray, resized to cover `size` and centre-cropped; empty if absent.
inline cv::Mat sample(const std::string& name, cv::Size size = {320, 240}) {
  const std::string path = std::string(kOpencvData) + "/" + name;
  if (!std::filesystem::exists(path)) return {};
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) return {};
  const double s = std::max(double(size.width) / img.cols, double(size.height) / img.rows);
  cv::Mat r;
  cv::resize(img, r, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  const cv::Rect crop((r.cols - size.width) / 2, (r.rows - size.height) / 2, size.width,
                      size.height);
  return r(crop).clone();
}

}  // namespace roomcast::motion::test

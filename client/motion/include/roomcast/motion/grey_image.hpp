#pragma once
// The motion engine's own image and geometry types, so its core needs no OpenCV and builds
// unchanged for the phone page (WebAssembly). GreyImage is a borrowed view of 8-bit grey
// pixels (a camera buffer, a canvas' luma plane, a cv::Mat through motion/opencv.hpp): it
// never owns or copies, and the pixels must outlive every call that gets the view. GreyBuffer
// is an owned copy (the engine's block templates). Point, Point2d, Size and Rect follow
// OpenCV's conventions (x right, y down; a Rect holds x <= px < x + width), and Rect's
// intersection is OpenCV's, so the engine gives the same answers on either side of the
// adapter.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace roomcast::motion {

struct Point {
  int x = 0;
  int y = 0;
  friend Point operator+(Point a, Point b) { return {a.x + b.x, a.y + b.y}; }
  friend Point operator-(Point a, Point b) { return {a.x - b.x, a.y - b.y}; }
  friend Point operator*(Point a, int k) { return {a.x * k, a.y * k}; }
  friend bool operator==(Point a, Point b) = default;
};

struct Point2d {
  double x = 0.0;
  double y = 0.0;
  Point2d() = default;
  Point2d(double px, double py) : x(px), y(py) {}
  explicit Point2d(Point p) : x(p.x), y(p.y) {}
  friend Point2d operator+(Point2d a, Point2d b) { return {a.x + b.x, a.y + b.y}; }
  friend Point2d operator-(Point2d a, Point2d b) { return {a.x - b.x, a.y - b.y}; }
  friend Point2d operator*(double k, Point2d a) { return {a.x * k, a.y * k}; }
  friend bool operator==(Point2d a, Point2d b) = default;
};

struct Size {
  int width = 0;
  int height = 0;
  friend bool operator==(Size a, Size b) = default;
};

struct Rect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  bool empty() const { return width <= 0 || height <= 0; }
  bool contains(Point p) const {
    return x <= p.x && p.x < x + width && y <= p.y && p.y < y + height;
  }
  friend bool operator==(const Rect& a, const Rect& b) = default;
  // The overlap of a and b; an empty Rect when they do not overlap (OpenCV's operator&,
  // written so that no intermediate sum overflows).
  friend Rect operator&(Rect a, const Rect& b) {
    if (a.empty() || b.empty()) return {};
    const Rect& x_min = a.x < b.x ? a : b;
    const Rect& x_max = a.x < b.x ? b : a;
    const Rect& y_min = a.y < b.y ? a : b;
    const Rect& y_max = a.y < b.y ? b : a;
    if ((x_min.x < 0 && x_min.x + x_min.width < x_max.x) ||
        (y_min.y < 0 && y_min.y + y_min.height < y_max.y))
      return {};
    Rect r{x_max.x, y_max.y, std::min(x_min.width - (x_max.x - x_min.x), x_max.width),
           std::min(y_min.height - (y_max.y - y_min.y), y_max.height)};
    return r.empty() ? Rect{} : r;
  }
  Rect& operator&=(const Rect& b) { return *this = *this & b; }
};

// A borrowed 8-bit grey image: row y starts at data + y * stride (stride >= width bytes).
struct GreyImage {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;

  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  Size size() const { return {width, height}; }
  const std::uint8_t* row(int y) const { return data + static_cast<std::ptrdiff_t>(y) * stride; }
  // The part inside `r` (which must lie inside the image), still borrowed.
  GreyImage crop(const Rect& r) const { return {row(r.y) + r.x, r.width, r.height, stride}; }
};

// An owned grey image with rows packed (stride == width).
class GreyBuffer {
 public:
  GreyBuffer() = default;
  // Copies the pixels of `src`.
  explicit GreyBuffer(const GreyImage& src)
      : pixels_(static_cast<std::size_t>(std::max(0, src.width)) * std::max(0, src.height)),
        width_(src.width),
        height_(src.height) {
    for (int y = 0; y < height_; ++y)
      std::copy_n(src.row(y), width_, pixels_.data() + static_cast<std::size_t>(y) * width_);
  }
  GreyImage view() const { return {pixels_.data(), width_, height_, width_}; }
  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return pixels_.empty(); }

 private:
  std::vector<std::uint8_t> pixels_;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace roomcast::motion

#pragma once
// A tiny synthetic scene for the tracker's unit tests: a two-coloured "head" (skin face,
// dark hair on top) moving over a textured, noisy background. Deterministic per seed.
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "roomcast/tracking/tracker.hpp"

namespace blob {

inline cv::Mat background(cv::Size size, int seed) {
  cv::RNG rng(seed);
  cv::Mat small(size.height / 16 + 1, size.width / 16 + 1, CV_8UC3);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar(30, 40, 50), cv::Scalar(170, 190, 150));
  cv::Mat bg;
  cv::resize(small, bg, size, 0, 0, cv::INTER_LINEAR);
  return bg;
}

inline roomcast::tracking::Ellipse pathAt(int frame, cv::Size size) {
  const double t = frame / 30.0;
  return {size.width * (0.5 + 0.3 * std::sin(t * 1.3)),
          size.height * (0.5 + 0.2 * std::sin(t * 2.1)), 18.0, 23.0};
}

// Draws the head; `back` draws it from behind (all hair).
inline void drawHead(cv::Mat& img, const roomcast::tracking::Ellipse& e, bool back = false) {
  const cv::Point c(cvRound(e.x), cvRound(e.y));
  const cv::Size axes(cvRound(e.hx), cvRound(e.hy));
  cv::ellipse(img, c, axes, 0, 0, 360, cv::Scalar(30, 40, 70), cv::FILLED);  // hair
  if (!back)
    cv::ellipse(img, cv::Point(c.x, c.y + axes.height / 4),
                cv::Size(axes.width * 4 / 5, axes.height * 3 / 4), 0, 0, 360,
                cv::Scalar(120, 160, 225), cv::FILLED);  // face
}

inline void addNoise(cv::Mat& img, cv::RNG& rng, double sigma = 3.0) {
  cv::Mat noise(img.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(sigma));
  cv::Mat tmp;
  img.convertTo(tmp, CV_16SC3);
  tmp += noise;
  tmp.convertTo(img, CV_8UC3);
}

struct Scene {
  cv::Size size{320, 240};
  cv::Mat bg = background(size, 7);
  cv::RNG rng{11};

  cv::Mat frame(int i, bool visible = true, bool back = false) {
    cv::Mat img = bg.clone();
    if (visible) drawHead(img, pathAt(i, size), back);
    addNoise(img, rng);
    return img;
  }
};

// A model enrolled like a real one: from a noisy frame (with another noise draw than the
// frames the tests track in).
inline roomcast::tracking::TargetModel model(const std::string& view, bool back = false) {
  Scene s;
  cv::Mat img = s.bg.clone();
  const auto e = pathAt(0, s.size);
  drawHead(img, e, back);
  cv::RNG rng(99);
  addNoise(img, rng);
  roomcast::tracking::TargetModel m;
  roomcast::tracking::makeTargetModel(view, img, e, {}, m);
  return m;
}

inline double iou(const roomcast::tracking::Ellipse& a, const roomcast::tracking::Ellipse& b) {
  const cv::Rect2d ra(a.x - a.hx, a.y - a.hy, 2 * a.hx, 2 * a.hy);
  const cv::Rect2d rb(b.x - b.hx, b.y - b.hy, 2 * b.hx, 2 * b.hy);
  const double inter = (ra & rb).area();
  return inter / (ra.area() + rb.area() - inter);
}

}  // namespace blob

#include "roomcast/tracking/motion_evidence.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

namespace {

// The model's background image is refreshed every this many frames while a region is frozen
// (inside the region it does not change; the box moves a few px per frame at most).
constexpr int kBackgroundImageEvery = 8;

// Pixels of the integral image `ii` (CV_32S, one larger than the mask) that are set, in `r`
// (already inside the mask).
double sumIn(const cv::Mat& ii, const cv::Rect& r) {
  if (r.width <= 0 || r.height <= 0) return 0;
  const int x0 = r.x, y0 = r.y, x1 = r.x + r.width, y1 = r.y + r.height;
  return static_cast<double>(ii.at<int>(y1, x1) - ii.at<int>(y0, x1) - ii.at<int>(y1, x0) +
                             ii.at<int>(y0, x0));
}

cv::Rect toSmall(const cv::Rect2d& r, double scale, cv::Size small) {
  const int x0 = static_cast<int>(std::floor(r.x * scale));
  const int y0 = static_cast<int>(std::floor(r.y * scale));
  const int x1 = static_cast<int>(std::ceil((r.x + r.width) * scale));
  const int y1 = static_cast<int>(std::ceil((r.y + r.height) * scale));
  return cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)) & cv::Rect({}, small);
}

}  // namespace

MotionEvidence::MotionEvidence(const Tracker::Params& params) : params_(params) {}

void MotionEvidence::reset() {
  size_ = {};
  mog_.release();
  available_ = false;
  camera_moved_ = false;
  global_fraction_ = 0;
  prev_f_.release();
}

void MotionEvidence::newModel() {
  if (!mog_) {
    // On the grey image (a third of the colour model's time; a person differs from the wall
    // behind him in brightness nearly always). Shadows are not detected: a person's shadow
    // next to him is evidence of him as well. varThreshold 16 (4 sigma) is MOG2's default.
    mog_ = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
    // Three modes per pixel, not five: a fixed camera's background is a surface, a flicker
    // and a passer-by; each mode costs per pixel and frame.
    mog_->setNMixtures(3);
  }
  frames_ = 0;  // the next apply() runs at rate 1, which makes MOG2 start a new model
  since_model_s_ = 0;
  bg_image_age_ = 1 << 20;
}

cv::Rect2d MotionEvidence::freezeRegion(const Ellipse& e) const {
  const double body = params_.evidence_body_heights * 2 * e.hy;
  return {e.x - 1.5 * e.hx, e.y - 1.5 * e.hy, 3 * e.hx, 2.5 * e.hy + body};
}

// The camera moved when the image shifted as a whole: each quadrant's shift against the previous
// frame (phase correlation) and at least three of the four above the threshold. A person
// walking close to the camera (the strongest edges in a plain room) shifts one or two
// quadrants, not three; the whole image's correlation alone follows him.
bool MotionEvidence::detectCameraMotion() {
  cv::cvtColor(small_, grey_, cv::COLOR_BGR2GRAY);
  grey_.convertTo(grey_f_, CV_32F);
  bool moved = false;
  shift_ = {};
  const int qw = grey_f_.cols / 2, qh = grey_f_.rows / 2;
  if (params_.evidence_camera_shift_px > 0 && !prev_f_.empty() &&
      prev_f_.size() == grey_f_.size() && qw >= 8 && qh >= 8) {
    if (window_.size() != cv::Size(qw, qh)) cv::createHanningWindow(window_, {qw, qh}, CV_32F);
    const double limit = params_.evidence_camera_shift_px * scale_;
    int above = 0;
    cv::Point2d sum;
    for (int q = 0; q < 4; ++q) {
      const cv::Rect r((q % 2) * qw, (q / 2) * qh, qw, qh);
      const cv::Point2d d = cv::phaseCorrelate(prev_f_(r).clone(), grey_f_(r).clone(), window_);
      if (std::hypot(d.x, d.y) > limit) {
        ++above;
        sum += d;
      }
    }
    moved = above >= 3;
    if (above > 0) shift_ = sum / above;
  }
  std::swap(prev_f_, grey_f_);
  return moved;
}

void MotionEvidence::update(const cv::Mat& bgr, double dt_s, const std::optional<Ellipse>& freeze) {
  available_ = false;
  camera_moved_ = false;
  if (!enabled() || bgr.empty()) return;
  if (bgr.size() != size_ || !mog_) {
    size_ = bgr.size();
    // An integer factor: INTER_AREA's fast path (a box average) needs one. The frame is
    // cropped to a multiple of it (at most factor - 1 px of the right and bottom edges are not
    // modelled).
    // The model holds as many pixels as a 4:3 image motion_evidence_width_px wide, whatever
    // the frame's shape (MOG2 costs ~35 ns per pixel; a portrait 540x960 frame at a third of
    // its width held three times as many and took 3 ms).
    const double w = params_.motion_evidence_width_px;
    factor_ = std::max(1, static_cast<int>(std::lround(
                              std::sqrt(static_cast<double>(size_.area()) / (w * w * 0.75)))));
    scale_ = 1.0 / factor_;
    prev_f_.release();
    newModel();
  }
  if (factor_ > 1) {
    const cv::Rect crop(0, 0, size_.width - size_.width % factor_,
                        size_.height - size_.height % factor_);
    cv::resize(bgr(crop), small_, cv::Size(crop.width / factor_, crop.height / factor_), 0, 0,
               cv::INTER_AREA);
  } else {
    bgr.copyTo(small_);
  }

  const bool shifted = detectCameraMotion();
  if (!(dt_s >= 0) || !std::isfinite(dt_s)) dt_s = 0;
  // The first frames of a model are averaged (rate 1/(n+1)), then the model forgets with the
  // time constant evidence_learn_s, whatever the frame rate.
  const double rate = std::min(
      1.0, std::max(dt_s / params_.evidence_learn_s, 1.0 / static_cast<double>(frames_ + 1)));

  cv::Rect frozen;
  if (freeze && frames_ > 0) frozen = toSmall(freezeRegion(*freeze), scale_, grey_.size());
  if (frozen.area() > 0) {
    mog_->apply(grey_, fg_, 0.0);  // classify against the model as it is
    if (bg_image_age_ >= kBackgroundImageEvery) {
      mog_->getBackgroundImage(bg_image_);
      bg_image_age_ = 0;
    }
    ++bg_image_age_;
    grey_.copyTo(learn_);
    if (bg_image_.size() == grey_.size() && bg_image_.type() == grey_.type())
      bg_image_(frozen).copyTo(learn_(frozen));
    mog_->apply(learn_, scratch_, rate);
  } else {
    mog_->apply(grey_, fg_, rate);
    bg_image_age_ = 1 << 20;
  }
  ++frames_;
  since_model_s_ += dt_s;

  cv::threshold(fg_, mask01_, 0, 1, cv::THRESH_BINARY);  // MOG2 marks foreground 255
  cv::integral(mask01_, integral_, CV_32S);
  const double total = static_cast<double>(fg_.total());
  global_fraction_ = total > 0 ? sumIn(integral_, cv::Rect({}, fg_.size())) / total : 0.0;
  if (shifted || (frames_ > 1 && global_fraction_ > params_.evidence_global_fraction)) {
    // The camera moved (or the light changed everywhere): the model is wrong everywhere.
    camera_moved_ = true;
    newModel();
    return;
  }
  available_ = since_model_s_ >= params_.evidence_warmup_s && frames_ > 1;
}

double MotionEvidence::evidence(const Ellipse& e) const {
  if (!available_ || integral_.empty()) return 0.0;
  if (!std::isfinite(e.x) || !std::isfinite(e.y) || !(e.hx > 0) || !(e.hy > 0)) return 0.0;
  const cv::Size small = fg_.size();
  const cv::Rect head = toSmall({e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy}, scale_, small);
  const cv::Rect body =
      toSmall({e.x - 1.2 * e.hx, e.y + e.hy, 2.4 * e.hx, params_.evidence_body_heights * 2 * e.hy},
              scale_, small);
  const double area = static_cast<double>(head.area()) + body.area();
  if (area <= 0) return 0.0;
  return (sumIn(integral_, head) + sumIn(integral_, body)) / area;
}

}  // namespace roomcast::tracking

#include "roomcast/tracking/person_finder.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

namespace {

constexpr int kMotionWidthPx = 320;  // the background model's image width

std::string frameList(const std::vector<std::pair<long, int>>& frames) {
  std::string s;
  const std::size_t n = std::min<std::size_t>(frames.size(), 8);
  for (std::size_t i = 0; i < n; ++i)
    s += fmt::format("{}{} ({})", i ? ", " : "", frames[i].first, frames[i].second);
  if (frames.size() > n) s += fmt::format(" and {} more", frames.size() - n);
  return s;
}

}  // namespace

PersonFinder::PersonFinder(PersonFinderParams params)
    : params_(params), mog_(cv::createBackgroundSubtractorMOG2(500, 16, false)) {
  hog_.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector());
}

void PersonFinder::feed(const cv::Mat& bgr, double t_s) {
  if (bgr.empty() || bgr.channels() != 3) return;
  const long frame = frame_++;
  if (frame == 0) {
    first_s_ = t_s;
    next_check_s_ = t_s + params_.learn_s;
  }
  // The background model sees every frame (small and grey: a few tenths of a millisecond).
  const double ms = std::min(1.0, static_cast<double>(kMotionWidthPx) / bgr.cols);
  cv::resize(bgr, small_, cv::Size(), ms, ms, cv::INTER_AREA);
  cv::cvtColor(small_, grey_, cv::COLOR_BGR2GRAY);
  mog_->apply(grey_, fg_);
  if (t_s < next_check_s_) return;
  next_check_s_ = t_s + params_.detect_every_s;
  ++checked_;
  const double hs = std::min(1.0, static_cast<double>(params_.max_width_px) / bgr.cols);
  cv::Mat search;
  if (hs < 1.0)
    cv::resize(bgr, search, cv::Size(), hs, hs, cv::INTER_AREA);
  else
    search = bgr;
  std::vector<cv::Rect> found;
  std::vector<double> weights;
  hog_.detectMultiScale(search, found, weights, params_.hit_threshold, cv::Size(8, 8),
                        cv::Size(16, 16), 1.05, 2.0);
  std::vector<PersonSighting> moving;
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  for (const cv::Rect& r : found) {
    ++detections_;
    const cv::Rect body = cv::Rect(cvRound(r.x / hs), cvRound(r.y / hs), cvRound(r.width / hs),
                                   cvRound(r.height / hs)) &
                          image;
    if (body.area() <= 0) continue;
    // Its foreground fraction in the background model's image.
    const cv::Rect m =
        cv::Rect(cvRound(body.x * ms), cvRound(body.y * ms), std::max(1, cvRound(body.width * ms)),
                 std::max(1, cvRound(body.height * ms))) &
        cv::Rect(0, 0, fg_.cols, fg_.rows);
    const double motion =
        m.area() > 0 ? cv::countNonZero(fg_(m)) / static_cast<double>(m.area()) : 0.0;
    if (motion < params_.min_motion_fraction) {
      ++static_detections_;
      continue;
    }
    PersonSighting s;
    s.frame = frame;
    s.body = body;
    s.motion = motion;
    const double hy = params_.head_hy_of_box * body.height;
    s.head = {body.x + 0.5 * body.width, body.y + params_.head_centre_of_box * body.height,
              params_.head_aspect * hy, hy};
    moving.push_back(s);
  }
  if (moving.size() == 1)
    sightings_.push_back(moving.front());
  else if (moving.size() > 1)
    several_.emplace_back(frame, static_cast<int>(moving.size()));
}

PersonFinder::Result PersonFinder::result() const {
  Result r;
  if (checked_ == 0) {
    r.why = fmt::format(
        "no frame was searched for people: {} frames are less than the {:.1f} s the background "
        "model learns",
        frame_, params_.learn_s);
    return r;
  }
  if (!several_.empty() && several_.size() >= sightings_.size()) {
    r.why = fmt::format(
        "several people moving at once in {} of {} frames searched (frame (people): {}); "
        "enrol with --frame/--ellipse, or from a clip with only the lecturer in view",
        several_.size(), checked_, frameList(several_));
    return r;
  }
  if (static_cast<int>(sightings_.size()) < params_.min_sightings) {
    if (detections_ == 0)
      r.why = fmt::format("no person detected in {} frames searched", checked_);
    else
      r.why = fmt::format(
          "{} person detections in {} frames searched, {} of them not moving (a poster, a coat, "
          "a seated person), {} frames with one moving person; {} needed",
          detections_, checked_, static_detections_, sightings_.size(), params_.min_sightings);
    return r;
  }
  r.found = true;
  r.sightings = sightings_;
  return r;
}

}  // namespace roomcast::tracking

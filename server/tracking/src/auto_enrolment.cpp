#include "roomcast/tracking/auto_enrolment.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 1.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

AutoEnroller::AutoEnroller(AutoEnrolParams params, Tracker::Params tracker,
                           UprightFaceDetector::Params face)
    : params_(params), tracker_params_(std::move(tracker)), faces_([&] {
        face.min_face_px = params.min_face_px;
        face.min_neighbors = params.min_neighbors;
        return face;
      }()) {
  if (!params_.confirm_cascade.empty()) {
    UprightFaceDetector::Params c = face;
    c.cascade_path = params_.confirm_cascade;
    c.min_face_px = params_.min_face_px;
    c.min_neighbors = 3;
    confirm_ = std::make_unique<UprightFaceDetector>(c);
  }
  if (!params_.eye_cascade.empty()) {
    UprightFaceDetector::Params c = face;
    c.cascade_path = params_.eye_cascade;
    c.min_face_px = 8;
    c.min_neighbors = 3;
    eyes_ = std::make_unique<UprightFaceDetector>(c);
  }
}

bool AutoEnroller::confirmed(const cv::Mat& bgr, const cv::Rect& face) {
  if (eyes_ && face.width >= params_.min_eye_face_px) {
    const cv::Rect upper =
        cv::Rect(face.x, face.y, face.width, face.height / 2) & cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (upper.area() <= 0) return false;
    // An eye is about a fifth of the face wide; the eye cascade's window is 20 px: enlarge.
    cv::Mat region = bgr(upper);
    if (upper.width < 160)
      cv::resize(region, region, cv::Size(), 160.0 / upper.width, 160.0 / upper.width);
    if (eyes_->detectStandard(region).empty()) return false;
  }
  if (!confirm_) return true;
  const cv::Rect around =
      cv::Rect(face.x - face.width / 2, face.y - face.height / 2, 2 * face.width, 2 * face.height) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (around.area() <= 0) return false;
  for (cv::Rect f : confirm_->detectStandard(bgr(around))) {
    f.x += around.x;
    f.y += around.y;
    const double inter = (f & face).area();
    if (inter / (f.area() + face.area() - inter) > 0.4) return true;
  }
  return false;
}

std::optional<TrackStatus> AutoEnroller::trackerStatus() const {
  if (!tracker_) return std::nullopt;
  return tracker_->status();
}

Ellipse AutoEnroller::headFromFace(const cv::Rect& f) const {
  Ellipse e;
  e.x = f.x + f.width / 2.0;
  e.y = f.y + f.height / 2.0 - params_.head_up * f.height;
  e.hx = params_.head_hx * f.width;
  e.hy = params_.head_hy * f.height;
  return e;
}

bool AutoEnroller::skinLike(const cv::Mat& bgr, const cv::Rect& face) const {
  const cv::Rect inner =
      cv::Rect(face.x + face.width / 4, face.y + face.height / 4, face.width / 2, face.height / 2) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (inner.area() <= 0) return false;
  cv::Mat ycrcb, mask;
  cv::cvtColor(bgr(inner), ycrcb, cv::COLOR_BGR2YCrCb);
  cv::inRange(ycrcb, cv::Scalar(0, 133, 77), cv::Scalar(255, 173, 127), mask);
  return cv::countNonZero(mask) >= params_.min_skin_fraction * inner.area();
}

bool AutoEnroller::feed(const cv::Mat& bgr) {
  return feed(bgr, static_cast<double>(frame_) / (params_.fps > 0 ? params_.fps : 30.0));
}

bool AutoEnroller::feed(const cv::Mat& bgr, double t_s) {
  if (bgr.empty() || bgr.type() != CV_8UC3 || !std::isfinite(t_s)) return false;
  now_s_ = t_s;
  if (!tracker_)
    lookForFront(bgr);
  else
    track(bgr);
  ++frame_;
  return true;
}

void AutoEnroller::lookForFront(const cv::Mat& bgr) {
  // The largest detection that passes the checks; the checks (two more cascades) run on the
  // candidates from the largest down and stop at the first that passes.
  std::vector<cv::Rect> found = faces_.detectStandard(bgr);
  std::sort(found.begin(), found.end(),
            [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  const cv::Rect* best = nullptr;
  for (const auto& f : found)
    if (f.width >= params_.min_face_px && skinLike(bgr, f) && confirmed(bgr, f)) {
      best = &f;
      break;
    }
  if (!best) return;  // frames without a face neither add nor restart
  const Ellipse head = headFromFace(*best);
  if (!front_ellipses_.empty()) {
    const Ellipse& last = front_ellipses_.back();
    if (std::hypot(head.x - last.x, head.y - last.y) > params_.max_jump * best->width) {
      front_samples_.clear();  // a different face, or a false detection before: start over
      front_ellipses_.clear();
    }
  }
  constexpr double kSlack = 1e-6;  // frame times are rounded: 6 frames at 30 fps are 0.2 s
  if (now_s_ - last_sample_s_ < params_.sample_every_s - kSlack) return;
  TargetModel m;
  if (!makeTargetModel("front", bgr, head, tracker_params_.layout, m)) return;
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  if (front_samples_.empty()) first_gray_ = gray;
  front_samples_.push_back(std::move(m));
  front_ellipses_.push_back(head);
  last_sample_s_ = now_s_;
  if (static_cast<int>(front_samples_.size()) < std::max(1, params_.front_frames)) return;
  if (first_gray_.size() == gray.size()) {
    cv::Mat diff;
    cv::absdiff(gray, first_gray_, diff);
    const cv::Rect box =
        cv::Rect(static_cast<int>(head.x - head.hx), static_cast<int>(head.y - head.hy),
                 static_cast<int>(2 * head.hx), static_cast<int>(2 * head.hy)) &
        cv::Rect(0, 0, gray.cols, gray.rows);
    const double here = box.area() > 0 ? cv::mean(diff(box))[0] : 0.0;
    const double everywhere = cv::mean(diff)[0];
    if (here < params_.min_motion_ratio * std::max(everywhere, 0.5)) {
      // Nothing moved there: a static look-alike. Slide the window on.
      front_samples_.erase(front_samples_.begin());
      front_ellipses_.erase(front_ellipses_.begin());
      first_gray_ = gray;  // approximate: the next run's reference is now
      return;
    }
  }

  models_ = {averageModels(front_samples_)};
  views_.push_back({"front", frame_, head, 1.0});
  if (std::string err = Tracker::validate(tracker_params_, models_); !err.empty())
    throw std::runtime_error("automatic enrolment: " + err);
  tracker_ = Tracker::create(tracker_params_, models_);
  tracker_->initAround({head}, 0.15 * head.hx);
  last_face_s_ = now_s_;
}

bool AutoEnroller::faceOnHead(const cv::Mat& bgr, const Ellipse& head) {
  // The head's box, widened: the face may sit off the colour centre (hair above it).
  const cv::Rect box(static_cast<int>(head.x - 1.5 * head.hx),
                     static_cast<int>(head.y - 1.5 * head.hy), static_cast<int>(3.0 * head.hx),
                     static_cast<int>(3.0 * head.hy));
  const cv::Rect roi = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (roi.width < params_.min_face_px || roi.height < params_.min_face_px) return false;
  const cv::Mat head_img = bgr(roi);
  for (const auto& f : faces_.detectStandard(head_img))
    if (f.width >= params_.min_face_px && skinLike(head_img, f)) return true;
  return false;
}

void AutoEnroller::capture(const std::string& view, const cv::Mat& bgr, const Ellipse& e,
                           double rho) {
  TargetModel m;
  if (!makeTargetModel(view, bgr, e, tracker_params_.layout, m)) return;
  const auto same = [&](const TargetModel& t) { return t.view == view; };
  if (auto it = std::find_if(models_.begin(), models_.end(), same); it != models_.end())
    *it = std::move(m);
  else
    models_.push_back(std::move(m));
  const auto same_view = [&](const EnrolledView& v) { return v.view == view; };
  const EnrolledView ev{view, frame_, e, rho};
  if (auto it = std::find_if(views_.begin(), views_.end(), same_view); it != views_.end())
    *it = ev;
  else
    views_.push_back(ev);
  // Keep the order front, side, back whatever order they were captured in.
  const auto rank = [](const std::string& v) { return v == "front" ? 0 : v == "side" ? 1 : 2; };
  std::stable_sort(models_.begin(), models_.end(), [&](const TargetModel& a, const TargetModel& b) {
    return rank(a.view) < rank(b.view);
  });
  tracker_->setModels(models_);
}

void AutoEnroller::track(const cv::Mat& bgr) {
  const TrackResult r = tracker_->update(bgr);
  if (!r.frame_ok || r.scores.empty()) return;
  const bool confident =
      r.status == TrackStatus::Tracking && r.found_fraction >= params_.confident_fraction;
  if (!confident) {
    chain_ = false;
    return;
  }
  const Ellipse head = r.estimate.ellipse();
  if (now_s_ - last_face_check_s_ >= params_.face_check_s - 1e-6 || !chain_) {
    face_on_head_ = faceOnHead(bgr, head);
    last_face_check_s_ = now_s_;
  }
  const double rho = r.scores[0].rho_smoothed;  // models_[0] is the front model
  if (face_on_head_) {
    chain_ = true;
    last_face_s_ = now_s_;
  }
  if (!chain_ || now_s_ - last_face_s_ > params_.max_s_since_face + 1e-6) return;
  if (face_on_head_) {
    front_rhos_.push_back(rho);
    front_level_ = median(front_rhos_);
    return;
  }
  const double drop = front_level_ - rho;
  const bool have_side = std::any_of(views_.begin(), views_.end(),
                                     [](const EnrolledView& v) { return v.view == "side"; });
  if (!have_side && drop >= params_.side_drop && drop < params_.back_drop) {
    capture("side", bgr, head, rho);
    return;
  }
  if (drop >= params_.back_drop) {
    const auto back = std::find_if(views_.begin(), views_.end(),
                                   [](const EnrolledView& v) { return v.view == "back"; });
    if (back == views_.end() || rho < back->front_rho) capture("back", bgr, head, rho);
  }
}

}  // namespace roomcast::tracking

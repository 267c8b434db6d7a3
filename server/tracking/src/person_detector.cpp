#include "roomcast/tracking/person_detector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace roomcast::tracking {

namespace {

// Where the head sits in OpenCV's 64x128 people window (INRIA-trained: the person about 96 px
// tall with 16 px above and below). Measured on the synthetic classroom's people and
// vtest.avi's walkers: head centre (32 +- 12, 23 +- 8), head 9 +- 3 px wide, 12 px high.
constexpr double kWindowW = 64, kWindowH = 128;
constexpr double kHeadX = 32, kHeadY = 23, kHeadW = 9, kHeadH = 12;
// A region is resized so the window its head implies is this many times the detector's
// window (OpenCV's pyramid only shrinks: levels of 1.1 over the region, 1.5 windows high, then
// cover 0.67-1.5 x the implied size). At 1.25 (0.8-1.2) vtest.avi's standing man, a little
// smaller than his head implies, was missed on 9 of 12 runs; at 1.5 on 2 of 12.
constexpr double kRegionUpscale = 1.5;
constexpr double kPyramidStep = 1.1;
// Larger regions are not blown up further than this (a head of 2 px is not worth it).
constexpr double kMaxResize = 4.0;

// The implied scale of the window for a head ellipse: the mean of what its width and its
// height say.
double windowScale(const Ellipse& e) {
  return 0.5 * (2.0 * e.hx / kHeadW + 2.0 * e.hy / kHeadH);
}

bool usable(const Ellipse& e) {
  return std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.hx) && std::isfinite(e.hy) &&
         e.hx > 0.5 && e.hy > 0.5;
}

}  // namespace

PersonDetector::PersonDetector(const Tracker::Params& params) : params_(params) {
  hog_.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector());
}

std::vector<cv::Rect> PersonDetector::regions(cv::Size size,
                                              const std::vector<Ellipse>& heads) const {
  std::vector<cv::Rect> out;
  const cv::Rect image({}, size);
  for (std::size_t i = 0; i < heads.size() && i < kMaxHeads; ++i) {
    const Ellipse& e = heads[i];
    if (!usable(e)) continue;
    const double s = windowScale(e);
    // The implied window, widened by half a window on each side and a quarter above and
    // below (the head may be off its place in the window, the size off by a third).
    const double x0 = e.x - kHeadX * s - 0.5 * kWindowW * s;
    const double y0 = e.y - kHeadY * s - 0.25 * kWindowH * s;
    const cv::Rect r =
        cv::Rect(cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
                 cv::Size(static_cast<int>(std::ceil(2.0 * kWindowW * s)),
                          static_cast<int>(std::ceil(1.5 * kWindowH * s)))) &
        image;
    if (r.width < 8 || r.height < 8) continue;
    // A region that mostly overlaps one already there grows it instead (two hypotheses on
    // one person).
    bool merged = false;
    for (cv::Rect& o : out) {
      const double inter = (o & r).area();
      if (inter > 0.5 * std::min(o.area(), r.area())) {
        o |= r;
        merged = true;
        break;
      }
    }
    if (!merged) out.push_back(r);
  }
  return out;
}

void PersonDetector::searchRegion(const cv::Mat& bgr, const cv::Rect& region, double resize,
                                  std::vector<PersonDetection>& out) {
  const cv::Mat roi = bgr(region);
  const cv::Size scaled(static_cast<int>(std::lround(region.width * resize)),
                        static_cast<int>(std::lround(region.height * resize)));
  if (scaled.width < kWindowW || scaled.height < kWindowH) return;  // smaller than a window
  if (std::abs(resize - 1.0) < 1e-3) {
    scaled_ = roi;
  } else {
    cv::resize(roi, scaled_, scaled, 0, 0, resize < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  std::vector<cv::Rect> found;
  std::vector<double> weights;
  // Stride 8 (a HOG cell), no padding, groups of at least two raw windows (OpenCV's default
  // grouping); the SVM margin is thresholded after the grouping, which averages it.
  hog_.detectMultiScale(scaled_, found, weights, 0.0, cv::Size(8, 8), cv::Size(0, 0), kPyramidStep,
                        2.0);
  for (std::size_t k = 0; k < found.size(); ++k) {
    const double score = k < weights.size() ? weights[k] : 0.0;
    if (score < params_.detector_min_score) continue;
    const cv::Rect& f = found[k];
    out.push_back({cv::Rect2d(region.x + f.x / resize, region.y + f.y / resize, f.width / resize,
                              f.height / resize),
                   score});
  }
}

PersonDetections PersonDetector::detect(const cv::Mat& bgr, const std::vector<Ellipse>& heads,
                                        double time_s) {
  const auto t0 = std::chrono::steady_clock::now();
  PersonDetections result;
  result.time_s = time_s;
  result.frame_size = bgr.size();
  if (bgr.empty() || bgr.type() != CV_8UC3) return result;
  std::vector<cv::Rect> rs = regions(bgr.size(), heads);
  for (const cv::Rect& r : rs) {
    // The region spans 2 x 1.5 implied windows: resized so the implied window is
    // kRegionUpscale x the detector's.
    const double s = r.width / (2.0 * kWindowW);
    const double resize = std::min(kMaxResize, kRegionUpscale / std::max(s, 1e-3));
    searchRegion(bgr, r, resize, result.found);
  }
  result.searched = std::move(rs);
  if (params_.detector_width_px > 0) {
    const double resize = std::min(1.0, params_.detector_width_px / static_cast<double>(bgr.cols));
    searchRegion(bgr, cv::Rect({}, bgr.size()), resize, result.found);
    result.whole_frame = true;
  }
  result.detect_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::vector<Ellipse> detectorHeads(const TrackResult& r) {
  std::vector<Ellipse> heads;
  if (!r.frame_ok) return heads;
  heads.push_back(r.estimate.ellipse());
  for (const Hypothesis& h : r.hypotheses) {
    if (heads.size() >= PersonDetector::kMaxHeads) break;
    heads.push_back({h.x, h.y, h.hx, h.hy});
  }
  return heads;
}

Ellipse impliedHead(const PersonDetection& d) {
  const double s = d.box.width / kWindowW;
  return {d.box.x + kHeadX * s, d.box.y + kHeadY * s, 0.5 * kHeadW * s, 0.5 * kHeadH * s};
}

double detectionEvidence(const PersonDetections& d, const Ellipse& e) {
  if (!usable(e)) return 0.0;
  for (const PersonDetection& p : d.found) {
    const Ellipse h = impliedHead(p);
    // Within 1.5 head widths across and down of the implied head (the window's stride is 8 of
    // its 64 px, and the head's place in it varies by +-12 px), and a head width within a
    // factor 2 of the implied one.
    const double w = 2.0 * h.hx;
    const double ratio = e.hx / h.hx;
    if (std::abs(e.x - h.x) <= 1.5 * w && std::abs(e.y - h.y) <= 1.5 * w && ratio >= 0.5 &&
        ratio <= 2.0)
      return 1.0;
  }
  return 0.0;
}

}  // namespace roomcast::tracking

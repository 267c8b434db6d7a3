#pragma once
// PersonDetector: evidence that a person is where a hypothesis is, from OpenCV's HOG people
// detector (cv::HOGDescriptor::getDefaultPeopleDetector(), Dalal & Triggs 2005; ships with
// OpenCV, no download). It sees a person who has not moved since the background model started
// (standing at the lectern when the worker starts), which MotionEvidence cannot, and never a
// chair. It is slow (about 80-120 ms for a whole 640x480 frame on one core), so it searches
// only where the tracker's heads are: for each head ellipse the person window it implies (a
// HOG window is 64x128 px with the head centre at about (32, 23) and the head about 9 px wide),
// widened by half a window on each side, scaled so that window is 96 px wide and searched
// over sizes 0.67-1.5 of it; and, when `detector_width_px` > 0, the whole frame downscaled to
// that width (people at least 128 px tall there). The tracker consumes the result through
// Tracker::setDetections(); the worker runs detect() on its own thread at `detector_rate_hz`.
//
// detect() is pure computation on a frame (no I/O, no threads of its own; OpenCV may use its
// thread pool inside). One instance per thread; evidence() is a free function of the result.

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>

#include "roomcast/tracking/person_detections.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class PersonDetector {
 public:
  explicit PersonDetector(const Tracker::Params& params);

  // Whether the worker should run it at all (detector_rate_hz > 0).
  bool enabled() const { return params_.detector_rate_hz > 0; }

  // The regions detect() searches for these heads in a frame of `size` (frame px, inside the
  // frame, overlapping ones merged).
  std::vector<cv::Rect> regions(cv::Size size, const std::vector<Ellipse>& heads) const;

  // Runs the detector around `heads` (at most kMaxHeads of them, the first ones) and, when
  // detector_width_px > 0, over the whole frame downscaled. `bgr` is CV_8UC3; an empty or
  // other frame gives no detections. `time_s` is copied into the result.
  PersonDetections detect(const cv::Mat& bgr, const std::vector<Ellipse>& heads, double time_s);

  static constexpr std::size_t kMaxHeads = 3;

 private:
  void searchRegion(const cv::Mat& bgr, const cv::Rect& region, double resize,
                    std::vector<PersonDetection>& out);

  Tracker::Params params_;
  cv::HOGDescriptor hog_;
  cv::Mat scaled_;
};

// Where the detector should look after a tracker's frame: E[S] and then the hypotheses, at
// most PersonDetector::kMaxHeads (none when the frame was unusable).
std::vector<Ellipse> detectorHeads(const TrackResult& r);

}  // namespace roomcast::tracking

#pragma once
// What a person detector (PersonDetector) found on one frame, and the evidence it gives a head
// ellipse. Plain data and two pure functions; the tracker keeps the newest run
// (Tracker::setDetections()) and counts it as person evidence for detector_hold_s after its
// frame.

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

struct PersonDetection {
  cv::Rect2d box;    // the detector's window, frame px (the person fills its middle)
  double score = 0;  // the SVM's margin (higher: surer)
};

// One run of the detector on one frame.
struct PersonDetections {
  double time_s = std::nan("");    // the frame's time (Tracker::update's clock)
  cv::Size frame_size;             // the frame's size, px
  std::vector<cv::Rect> searched;  // the regions searched, frame px (for drawing, tests)
  std::vector<PersonDetection> found;
  bool whole_frame = false;  // the whole frame was searched too
  double detect_ms = 0;      // time the run took
};

// The head a detection's window implies: centre and half axes (frame px).
Ellipse impliedHead(const PersonDetection& d);

// Evidence in [0, 1] of a head ellipse `e` against `d`: 1 when a detection's implied head is
// near `e` (its centre within about 1.5 head widths across and down) and of about its size
// (head width within a factor 2), else 0.
double detectionEvidence(const PersonDetections& d, const Ellipse& e);

}  // namespace roomcast::tracking

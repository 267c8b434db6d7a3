#pragma once
// MotionEvidence: evidence that a person is where a hypothesis is, from motion against a
// background model of the fixed camera. A chair, a wall or the image's edge that happens to
// match the colour model never moves; a person has moved at some time since the model was
// learned. The frame is downscaled by an integer factor to about the area of a 4:3 image
// motion_evidence_width_px wide (160: 160x120 from 640x480, 184x104 from 1288x728), made grey and
// fed to OpenCV's BackgroundSubtractorMOG2; its foreground mask, summed in an integral image, gives
// the foreground fraction of a hypothesis's head box and of the body box below it (evidence()).
//
// A person who stops moving is not absorbed: update() takes the region of the person the
// tracker holds (freeze), and there the model does not learn. MOG2::apply() takes one
// learning rate for the whole image, so with a frozen region each frame is applied twice:
// once at rate 0 (the foreground mask, against the model as it is), once at the learning
// rate on a copy of the frame whose frozen region is the model's own background image
// (refreshed every few frames), so those pixels keep the background they had before the
// person arrived, for as long as the tracker holds him there. Without a frozen region one
// apply() does both.
//
// The cue is unavailable (available() false: neither evidence nor its absence) while the
// model warms up (motion_evidence_warmup_s after the first frame) and when the camera itself
// moves (a hand-held camera, a bumped one): when more than evidence_global_fraction of the
// image is foreground, or the image shifted by more than evidence_camera_shift_px against the
// previous frame in three of its four quadrants (phase correlation). A camera that moved starts a
// new background model (the old one is wrong everywhere) and warms up again.
//
// Lifecycle: construct with the tracker's parameters; update() once per frame before any
// evidence(); reset() forgets the background (a new frame size does it too). Pure
// computation, one thread at a time.

#include <optional>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include "roomcast/tracking/color_histogram.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

class MotionEvidence {
 public:
  explicit MotionEvidence(const Tracker::Params& params);

  bool enabled() const { return params_.motion_evidence_width_px > 0; }
  void reset();

  // One frame (BGR, full resolution), `dt_s` seconds after the previous one; `freeze` is the
  // tracked person's head ellipse in frame pixels (the model does not learn under it and the
  // body below it), or none.
  void update(const cv::Mat& bgr, double dt_s, const std::optional<Ellipse>& freeze);

  // Whether this frame's foreground means anything (warm model, still camera).
  bool available() const { return available_; }
  // Foreground fraction in [0, 1] of the head box of `e` and the body box below it (frame
  // pixels; the parts inside the image). 0 when unavailable or outside the image.
  double evidence(const Ellipse& e) const;
  // This frame's foreground fraction over the whole image.
  double globalFraction() const { return global_fraction_; }
  // The last frame's shift against the one before, small-image px: the mean over the image
  // quadrants that shifted more than the threshold (0, 0 when none did).
  cv::Point2d cameraShift() const { return shift_; }
  bool cameraMoved() const { return camera_moved_; }
  // The downscaled foreground mask (0 / 255) of the last update, for drawing and tests.
  const cv::Mat& foreground() const { return fg_; }
  double scale() const { return scale_; }

  // The region frozen for the head ellipse `e` (frame px): the head box widened to the
  // shoulders and the body below it, down to evidence_body_heights head heights.
  cv::Rect2d freezeRegion(const Ellipse& e) const;

 private:
  void newModel();
  bool detectCameraMotion();

  Tracker::Params params_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog_;
  cv::Size size_;     // frame size the model was made for
  double scale_ = 1;  // small / frame, 1 / factor_
  int factor_ = 1;    // frame px per small px
  cv::Mat small_, learn_, bg_image_, scratch_, fg_, mask01_, integral_;
  cv::Mat grey_, grey_f_, prev_f_, window_;
  double since_model_s_ = 0;  // seconds since the model was started
  long frames_ = 0;           // frames since the model was started
  int bg_image_age_ = 1 << 20;
  bool available_ = false, camera_moved_ = false;
  double global_fraction_ = 0;
  cv::Point2d shift_;
};

}  // namespace roomcast::tracking

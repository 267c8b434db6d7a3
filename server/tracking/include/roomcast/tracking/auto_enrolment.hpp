#pragma once
// Automatic enrolment of a person's target models (issue 7): the front model from a
// detected frontal face — the Viola-Jones box turned into the head ellipse, enlarged and
// moved up to include the hair — averaged over the first few detections; then the person is
// tracked with the colour particle filter and, as they turn away (front rho falls while the
// tracker stays confident and no frontal face is found on the head any more), a side model
// is captured at the first confident frame whose front rho has dropped by side_drop below
// the front level, and a back model at the confident frame of lowest front rho once it has
// dropped by back_drop. Each captured model joins the tracker's models at once, so tracking
// survives the turn.
//
// Side and back are captured only on an unbroken chain of confident frames since the face
// was last seen on the tracked head: once the tracker loses confidence the chain breaks
// (whatever it tracks afterwards may be someone else) until the face shows again.
// The front model needs detections spread over time on a region that moved (see
// min_motion_ratio). A detection counts only when its centre is skin-coloured (see
// min_skin_fraction) a second cascade confirms it (confirm_cascade) and, for faces large enough, an
// eye shows in its upper half.
//
// Works offline (roomcast-enroll --auto over a clip) and live (feed frames as they come;
// models() is usable at any time). Pure computation on frames; one thread; not copyable.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "roomcast/common/face_detector.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

namespace roomcast::tracking {

struct AutoEnrolParams {
  // Head ellipse from the face box (w x h): half axes head_hx * w, head_hy * h, centre
  // moved up by head_up * h (hair; the Haar box spans brows to mouth).
  double head_hx = 0.6;
  double head_hy = 0.75;
  double head_up = 0.12;
  int min_face_px = 24;
  int min_neighbors = 5;  // stricter than live detection: a few good frames suffice
  // A face box's inner half must be at least this fraction skin-coloured (YCrCb Cr in
  // [133, 173], Cb in [77, 127], the classic broad range): drops the cascade's false
  // positives on boards, posters and text, which would otherwise enrol a wall.
  double min_skin_fraction = 0.3;
  // A second, differently trained cascade must find the same face (IoU > 0.4 around it):
  // the two make different mistakes (floor boards, text), so agreement is rarely wrong.
  std::string confirm_cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml";
  // And an eye must be found in the box's upper half (Haar eye cascade, on the region
  // enlarged); faces narrower than min_eye_face_px are too small to check this way and rely
  // on the other checks.
  std::string eye_cascade = "/usr/share/opencv4/haarcascades/haarcascade_eye.xml";
  int min_eye_face_px = 48;
  int front_frames = 5;         // frontal detections averaged into the front model
  double sample_every_s = 0.2;  // time between those detections (spread over ~1 s)
  // Between the first and the last of them the face region must have changed: mean absolute
  // grey difference in the head box at least this many times the whole frame's. Static
  // look-alikes (a poster, a pattern on the wall) never pass; a person does once they move.
  double min_motion_ratio = 2.0;
  double max_jump = 1.5;            // successive detections further apart (x face width) restart
  double confident_fraction = 0.2;  // tracker: at least this sample fraction meets appearance
  double side_drop = 0.08;          // front rho this far under the front level: side view
  double back_drop = 0.2;           // this far under: back view (the lowest such frame wins)
  double face_check_s = 0.1;        // time between face checks on the tracked head
  // Side and back only within this long of the face last seen on the head: a turn takes a
  // second or two, and a long chain is likely to have drifted onto something else.
  double max_s_since_face = 2.5;
  // Frame rate assumed by feed(bgr) without a time (a clip's frames, one after another).
  double fps = 30.0;
};

// One captured view: frame index (frames fed, from 0), the head ellipse, the front rho.
struct EnrolledView {
  std::string view;
  long frame = -1;
  Ellipse ellipse;
  double front_rho = 1.0;
};

class AutoEnroller {
 public:
  // Throws std::runtime_error when the face cascade cannot be loaded.
  AutoEnroller(AutoEnrolParams params, Tracker::Params tracker,
               UprightFaceDetector::Params face = UprightFaceDetector::Params{});

  // Feeds the next BGR frame taken at t_s seconds (any origin, increasing): the timings
  // above are in seconds, so a live caller that can only look at some frames (face
  // detection is slow) enrols the same way as one fed every frame. Without a time, frames
  // are taken to be 1/fps apart. Returns false for an unusable frame (empty, not 3-channel).
  bool feed(const cv::Mat& bgr, double t_s);
  bool feed(const cv::Mat& bgr);

  bool hasFront() const { return !models_.empty(); }
  // front, then side and back when captured.
  const std::vector<TargetModel>& models() const { return models_; }
  const std::vector<EnrolledView>& views() const { return views_; }
  double frontLevel() const { return front_level_; }  // median front rho while the face shows
  long frames() const { return frame_; }
  const Tracker::Params& trackerParams() const { return tracker_params_; }
  std::optional<TrackStatus> trackerStatus() const;

 private:
  void lookForFront(const cv::Mat& bgr);
  void track(const cv::Mat& bgr);
  bool faceOnHead(const cv::Mat& bgr, const Ellipse& head);
  void capture(const std::string& view, const cv::Mat& bgr, const Ellipse& e, double rho);
  Ellipse headFromFace(const cv::Rect& face) const;
  bool skinLike(const cv::Mat& bgr, const cv::Rect& face) const;
  bool confirmed(const cv::Mat& bgr, const cv::Rect& face);

  AutoEnrolParams params_;
  Tracker::Params tracker_params_;
  UprightFaceDetector faces_;
  std::unique_ptr<UprightFaceDetector> confirm_;  // null when confirm_cascade is empty
  std::unique_ptr<UprightFaceDetector> eyes_;     // null when eye_cascade is empty
  std::unique_ptr<Tracker> tracker_;
  std::vector<TargetModel> front_samples_;
  std::vector<Ellipse> front_ellipses_;
  cv::Mat first_gray_;  // the frame of the first front sample of the current run
  double now_s_ = 0;    // time of the frame being fed
  double last_sample_s_ = -1e9;
  double last_face_check_s_ = -1e9;
  std::vector<TargetModel> models_;
  std::vector<EnrolledView> views_;
  std::vector<double> front_rhos_;  // while the face is on the head
  double front_level_ = 1.0;
  bool face_on_head_ = true;
  bool chain_ = true;  // confident on every frame since the face was last on the head
  double last_face_s_ = 0;
  std::optional<TargetModel> back_;
  EnrolledView back_view_;
  long frame_ = 0;
};

}  // namespace roomcast::tracking

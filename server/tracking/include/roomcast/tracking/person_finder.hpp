#pragma once
// PersonFinder: finds the one person to enrol in a camera mounted high on a wall, where faces
// are too small for the face detector (roomcast-enroll --auto's fallback). A person is a
// detection of OpenCV's HOG people detector (cv::HOGDescriptor::getDefaultPeopleDetector, no
// download) whose body box moves against a background model of the fixed camera (MOG2, learnt
// over the first learn_s seconds): a coat on a hook or a poster may look like a person, it
// does not move. The head is taken at the top of the body box: the detector's 64x128 window
// holds the person between about 1/8 and 7/8 of its height, so the head's ellipse is centred
// head_centre_of_box down the box, head_hy_of_box of its height tall.
//
// Every detect_every_s one frame is searched (frames downscaled to at most max_width_px);
// a checked frame with exactly one moving person is a sighting, one with several is noted
// (their frames and counts). result() says whether enough sightings of one person were made
// and, if not, why not in a sentence naming the frames and what was seen.
//
// Pure computation on frames; one thread; not copyable. Lifecycle: construct, feed() the
// frames in order, result() at any time.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/video/background_segm.hpp>

#include "roomcast/tracking/color_histogram.hpp"

namespace roomcast::tracking {

struct PersonFinderParams {
  double learn_s = 2.0;              // background learnt this long before detections count
  double detect_every_s = 0.5;       // one frame searched per this long
  int max_width_px = 800;            // frames wider than this are downscaled for HOG
  double hit_threshold = 0.0;        // HOG SVM margin a detection needs
  double min_motion_fraction = 0.1;  // foreground fraction of the body box: moving
  int min_sightings = 3;             // sightings of one person before it is enrolled
  double head_centre_of_box = 0.17;  // head centre below the box top, box heights
  double head_hy_of_box = 0.06;      // head half height, box heights
  double head_aspect = 0.8;          // head half width / half height
};

// A checked frame with exactly one moving person.
struct PersonSighting {
  long frame = 0;
  cv::Rect body;      // frame pixels
  double motion = 0;  // foreground fraction of the body box
  Ellipse head;
};

class PersonFinder {
 public:
  explicit PersonFinder(PersonFinderParams params = {});
  PersonFinder(const PersonFinder&) = delete;
  PersonFinder& operator=(const PersonFinder&) = delete;

  // The next BGR frame, taken at t_s seconds (increasing, any origin).
  void feed(const cv::Mat& bgr, double t_s);

  struct Result {
    bool found = false;
    std::vector<PersonSighting> sightings;  // with found: the ones to enrol from
    std::string why;                        // without: what was seen, naming the frames
  };
  Result result() const;
  // Every sighting so far (the newest last: its frame is the one just fed when it grew).
  const std::vector<PersonSighting>& sightings() const { return sightings_; }
  long frames() const { return frame_; }
  long framesChecked() const { return checked_; }

 private:
  PersonFinderParams params_;
  cv::HOGDescriptor hog_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog_;
  cv::Mat small_, grey_, fg_;
  double first_s_ = 0, next_check_s_ = 0;
  long frame_ = 0, checked_ = 0, detections_ = 0, static_detections_ = 0;
  std::vector<PersonSighting> sightings_;
  std::vector<std::pair<long, int>> several_;  // frame, moving people in it
};

}  // namespace roomcast::tracking

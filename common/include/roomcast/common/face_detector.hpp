#pragma once
// Ego-motion compensated face detection (seed: Scheuermann et al., ECVW 2011). Viola-Jones
// cascades are not rotation invariant; given the device roll (from the IMU's gravity, see
// client/imu) the frame is rotated to a virtual upright image on an enlarged canvas (nothing
// is cropped), the frontal cascade runs on it, and detections are mapped back to the
// original frame as rotated rectangles. Also the two baselines the seed compares against:
// the standard detector and brute force over several rotations.
//
// Lifecycle: construct (loads the cascade; throws std::runtime_error naming the file when
// it cannot), then detect*() any number of times. Not thread-safe (OpenCV's cascade keeps
// scratch buffers): one detector per thread.

#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>

namespace roomcast {

struct FaceDetection {
  cv::RotatedRect box;  // in the original frame; angle in OpenCV's convention (clockwise)
  double roll_deg = 0;  // roll that was compensated
};

class UprightFaceDetector {
 public:
  struct Params {
    std::string cascade_path =
        "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
    double scale_factor = 1.1;
    int min_neighbors = 3;
    int min_face_px = 24;
    // The rotated canvas holds at most this many times the frame's pixels; a larger canvas
    // (oblique rolls: up to 2.04x for 4:3 at 45 deg) is scaled down to it, which bounds the
    // cost at the price of faces close to min_face_px at oblique rolls (the choice of 1.8:
    // docs/notes/headers.md; measure with roomcast-eval face).
    double max_canvas_area_ratio = 1.8;
    // Rolls smaller than this are not compensated: the cascade itself tolerates about
    // +-15 deg, and IMU noise around 0 must not make the upright case worse.
    double skip_below_deg = 7.5;
  };

  UprightFaceDetector();
  explicit UprightFaceDetector(Params params);

  // Compensated: rotate by -roll_deg to upright, detect, map back.
  std::vector<FaceDetection> detect(const cv::Mat& frame, double roll_deg);
  // The unmodified cascade on the frame as it is.
  std::vector<cv::Rect> detectStandard(const cv::Mat& frame);
  // The same for faces of about a known size only: boxes min_px..max_px wide (min_px at least
  // Params::min_face_px); far fewer scales to scan where the head's size is known.
  std::vector<cv::Rect> detectSized(const cv::Mat& frame, int min_px, int max_px);
  // Brute force: the compensated path at `rotations` evenly spaced rolls, merged.
  std::vector<FaceDetection> detectBruteForce(const cv::Mat& frame, int rotations = 12);

  const Params& params() const { return params_; }

 private:
  std::vector<cv::Rect> runCascade(const cv::Mat& gray, int min_face_px, int max_face_px = 0);
  Params params_;
  cv::CascadeClassifier cascade_;
  cv::Mat gray_, canvas_;
};

// Warp that takes the frame to an upright canvas: rotation by -roll_deg about the frame
// centre, scaled by `scale`, translated so the whole frame fits; `canvas` gets its size.
cv::Matx23d uprightWarp(cv::Size frame, double roll_deg, double scale, cv::Size& canvas);

}  // namespace roomcast

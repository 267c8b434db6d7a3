#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/common/face_detector.hpp"

using namespace roomcast;

namespace {
const char* kCascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
const char* kVideo = "/usr/share/doc/opencv-doc/examples/data/Megamind.avi";

// A real frame with a face the standard detector finds (Debian's Megamind.avi).
bool faceFrame(cv::Mat& frame, cv::Rect& face) {
  cv::VideoCapture cap(kVideo);
  if (!cap.isOpened()) return false;
  UprightFaceDetector det;
  cv::Mat full;
  for (int i = 0; i < 200 && cap.read(full); ++i) {
    if (i % 10) continue;
    cv::resize(full, frame, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    auto faces = det.detectStandard(frame);
    if (faces.size() == 1) {
      face = faces[0];
      return true;
    }
  }
  return false;
}
}  // namespace

TEST(FaceDetector, MissingCascadeIsAClearError) {
  UprightFaceDetector::Params p;
  p.cascade_path = "/nonexistent/cascade.xml";
  try {
    UprightFaceDetector det(p);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cascade.xml"), std::string::npos);
  }
}

TEST(FaceDetector, UprightWarpKeepsTheWholeFrame) {
  for (double roll : {0.0, 15.0, 45.0, 90.0, -135.0, 180.0}) {
    cv::Size canvas;
    const cv::Matx23d w = uprightWarp({320, 240}, roll, 1.0, canvas);
    for (cv::Point2d p :
         {cv::Point2d(0, 0), cv::Point2d(319, 0), cv::Point2d(0, 239), cv::Point2d(319, 239)}) {
      const double x = w(0, 0) * p.x + w(0, 1) * p.y + w(0, 2);
      const double y = w(1, 0) * p.x + w(1, 1) * p.y + w(1, 2);
      EXPECT_GE(x, -0.5) << roll;
      EXPECT_LE(x, canvas.width - 0.5) << roll;
      EXPECT_GE(y, -0.5) << roll;
      EXPECT_LE(y, canvas.height - 0.5) << roll;
    }
  }
}

TEST(FaceDetector, CompensationFindsRotatedFaceWhereStandardFails) {
  if (!std::filesystem::exists(kCascade) || !std::filesystem::exists(kVideo)) GTEST_SKIP();
  cv::Mat frame;
  cv::Rect face;
  ASSERT_TRUE(faceFrame(frame, face));
  UprightFaceDetector det;
  const cv::Point2d centre = cv::Point2d(face.tl() + face.br()) * 0.5;
  for (double roll : {90.0, -90.0, 135.0}) {
    // The device rolled: content appears rotated counter-clockwise by `roll`.
    cv::Size canvas;
    const cv::Matx23d w = uprightWarp(frame.size(), -roll, 1.0, canvas);
    cv::Mat rotated;
    cv::warpAffine(frame, rotated, w, canvas);
    const cv::Point2d moved(w(0, 0) * centre.x + w(0, 1) * centre.y + w(0, 2),
                            w(1, 0) * centre.x + w(1, 1) * centre.y + w(1, 2));
    auto standard = det.detectStandard(rotated);
    bool standard_hit = false;
    for (auto& r : standard)
      standard_hit |= cv::norm(cv::Point2d(r.tl() + r.br()) * 0.5 - moved) < face.width * 0.5;
    EXPECT_FALSE(standard_hit) << roll;
    auto found = det.detect(rotated, roll + 2.0);  // a 2 degree IMU error
    ASSERT_FALSE(found.empty()) << roll;
    bool hit = false;
    for (auto& d : found) {
      if (cv::norm(cv::Point2d(d.box.center) - moved) < face.width * 0.5) {
        hit = true;
        EXPECT_NEAR(d.box.size.width, face.width, face.width * 0.5);
        EXPECT_NEAR(d.box.angle, -(roll + 2.0), 1e-3);
      }
    }
    EXPECT_TRUE(hit) << roll;
  }
}

TEST(FaceDetector, BadInputIsNoDetection) {
  if (!std::filesystem::exists(kCascade)) GTEST_SKIP();
  UprightFaceDetector det;
  EXPECT_TRUE(det.detect(cv::Mat(), 10).empty());
  EXPECT_TRUE(det.detect(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)), std::nan("")).empty());
  EXPECT_TRUE(det.detectStandard(cv::Mat()).empty());
}

// A size range around the face finds what the standard detector finds; one that excludes
// its size finds nothing; an empty range or frame is no detection.
TEST(FaceDetector, SizedDetectionScansOnlyTheGivenSizes) {
  if (!std::filesystem::exists(kCascade) || !std::filesystem::exists(kVideo)) GTEST_SKIP();
  cv::Mat frame;
  cv::Rect face;
  ASSERT_TRUE(faceFrame(frame, face));
  UprightFaceDetector det;
  const auto around = det.detectSized(frame, face.width * 2 / 3, face.width * 3 / 2);
  ASSERT_EQ(around.size(), 1u);
  EXPECT_GT((around[0] & face).area(), face.area() / 2);
  EXPECT_TRUE(det.detectSized(frame, face.width * 2, face.width * 4).empty());
  EXPECT_TRUE(det.detectSized(frame, 10, 20).empty());  // below min_face_px (24)
  EXPECT_TRUE(det.detectSized(cv::Mat(), 24, 100).empty());
}

// AutoEnroller: the front model from a detected, confirmed frontal face on Debian's
// Megamind.avi (skipped when opencv-doc is absent); unusable frames are refused; a frame
// without any face enrols nothing.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "roomcast/tracking/auto_enrolment.hpp"

namespace rt = roomcast::tracking;

TEST(AutoEnroller, RefusesUnusableFrames) {
  rt::AutoEnroller e({}, rt::Tracker::Params{});
  EXPECT_FALSE(e.feed(cv::Mat()));
  EXPECT_FALSE(e.feed(cv::Mat(240, 320, CV_8UC1, cv::Scalar(128))));
  EXPECT_EQ(e.frames(), 0);
}

TEST(AutoEnroller, NoFaceNoModel) {
  rt::AutoEnroller e({}, rt::Tracker::Params{});
  cv::Mat wall(240, 320, CV_8UC3, cv::Scalar(120, 160, 200));
  cv::RNG rng(3);
  for (int i = 0; i < 40; ++i) {
    cv::Mat f = wall.clone();
    cv::Mat noise(f.size(), CV_8UC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 20);
    f += noise;
    EXPECT_TRUE(e.feed(f));
  }
  EXPECT_FALSE(e.hasFront());
  EXPECT_TRUE(e.models().empty());
  EXPECT_FALSE(e.trackerStatus().has_value());
}

TEST(AutoEnroller, FindsMegamindsFace) {
  const std::string clip = "/usr/share/doc/opencv-doc/examples/data/Megamind.avi";
  if (!std::filesystem::exists(clip)) GTEST_SKIP() << clip << " absent (Debian's opencv-doc)";
  cv::VideoCapture cap(clip);
  ASSERT_TRUE(cap.isOpened());
  rt::AutoEnroller e({}, rt::Tracker::Params{});
  cv::Mat f;
  while (e.frames() < 60 && cap.read(f)) e.feed(f);
  ASSERT_TRUE(e.hasFront());
  ASSERT_FALSE(e.views().empty());
  const rt::EnrolledView& v = e.views().front();
  EXPECT_EQ(v.view, "front");
  EXPECT_EQ(e.models().front().view, "front");
  // The heroine's head is in the upper middle of the 720x528 frame, about 200 px wide.
  EXPECT_GT(v.ellipse.x, 200);
  EXPECT_LT(v.ellipse.x, 420);
  EXPECT_GT(v.ellipse.y, 120);
  EXPECT_LT(v.ellipse.y, 320);
  EXPECT_GT(v.ellipse.hx, 50);
  EXPECT_LT(v.ellipse.hx, 160);
  EXPECT_GT(v.ellipse.hy, v.ellipse.hx);  // a head is taller than wide (hair included)
  ASSERT_TRUE(e.trackerStatus().has_value());
}

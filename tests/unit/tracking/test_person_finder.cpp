// roomcast-enroll --auto from a high camera: the person finder (HOG people detector plus
// motion against a background model) finds the lecturer in the hard synthetic classroom's
// high back-corner camera, whose faces are too small for the face detector, and says why
// not when nobody moves or several people do.
#include <cmath>

#include <gtest/gtest.h>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/tracking/person_finder.hpp"

using namespace roomcast;
using roomcast::tracking::PersonFinder;

namespace {

RoomConfig hardRoom() {
  return loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom-hard.yaml");
}

// Runs the finder over `seconds` of camera `id`; prints what it said.
PersonFinder::Result find(const SyntheticScene& scene, int cam, double seconds, long& frames) {
  PersonFinder finder;
  cv::Mat image;
  const auto n = static_cast<std::int64_t>(seconds * scene.fps());
  for (std::int64_t f = 0; f < n; ++f) {
    scene.render(f, cam, image);
    finder.feed(image, static_cast<double>(f) / scene.fps());
  }
  const auto r = finder.result();
  const std::string what = r.found ? std::to_string(r.sightings.size()) + " sightings" : r.why;
  std::printf("camera %d %dx%d: %ld frames, %ld searched: %s\n", cam, image.cols, image.rows,
              finder.frames(), finder.framesChecked(), what.c_str());
  frames = finder.frames();
  return r;
}

// How many sightings have their head on the lecturer's (within two head heights).
int onTheLecturer(const SyntheticScene& scene, int cam, const PersonFinder::Result& r) {
  int on = 0;
  for (const auto& s : r.sightings) {
    const CameraTruth ct = scene.truth(s.frame).cameras[cam];
    if (std::hypot(s.head.x - ct.x_px, s.head.y - ct.y_px) < 2.0 * std::max(ct.hy_px, 4.0)) ++on;
  }
  return on;
}

}  // namespace

TEST(PersonFinder, FindsTheLecturerFromTheBackOfTheClassroom) {
  const RoomConfig room = loadRoomConfig(ROOMCAST_SOURCE_DIR "/config/classroom.yaml");
  const SyntheticScene scene(room, 1);
  const int cam = scene.cameraIndex("cam1");  // 2.2 m high at the back wall, faces ~30 px
  long frames = 0;
  const auto r = find(scene, cam, 8.0, frames);
  ASSERT_TRUE(r.found) << r.why;
  EXPECT_GE(static_cast<int>(r.sightings.size()), 3);
  EXPECT_GE(onTheLecturer(scene, cam, r), static_cast<int>(r.sightings.size()) - 1);
}

// In the hard classroom the second person, dressed like the lecturer, walks through the high
// back-corner camera while the lecturer is out of it: whatever the finder says, it names the
// frames, and what it enrols is the lecturer.
TEST(PersonFinder, InTheHardClassroomItNeverEnrolsTheOtherPersonSilently) {
  const SyntheticScene scene(hardRoom(), 3);
  const int cam = scene.cameraIndex("cam4");
  ASSERT_GE(cam, 0);
  long frames = 0;
  const auto r = find(scene, cam, 8.0, frames);
  if (r.found)
    EXPECT_GE(onTheLecturer(scene, cam, r), static_cast<int>(r.sightings.size()) - 1);
  else
    EXPECT_NE(r.why.find("frames"), std::string::npos) << r.why;
}

TEST(PersonFinder, NobodyMovingIsSaidSo) {
  const RoomConfig room = hardRoom();
  const SyntheticScene scene(room, 3);
  const int cam = scene.cameraIndex("cam4");
  cv::Mat image;
  scene.render(0, cam, image);
  PersonFinder finder;
  for (int f = 0; f < 60; ++f) finder.feed(image, f / 10.0);  // one still frame for 6 s
  const auto r = finder.result();
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.why.find("not moving") != std::string::npos ||
              r.why.find("no person detected") != std::string::npos)
      << r.why;
  EXPECT_NE(r.why.find("frames searched"), std::string::npos) << r.why;
}

TEST(PersonFinder, TooShortAClipIsSaidSo) {
  PersonFinder finder;
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(90, 90, 90));
  for (int f = 0; f < 10; ++f) finder.feed(image, f / 10.0);
  const auto r = finder.result();
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.why.find("background model learns"), std::string::npos) << r.why;
}

// HeadPoseService: head crops of two cameras of the synthetic classroom (cut around the
// ground-truth head, JPEG as a worker sends them) become a 3-D head pose on the service's
// own thread; crops that do not fit their camera are rejected and counted.
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "roomcast/common/image_codec.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/editor/head_pose_service.hpp"

using namespace roomcast;
using namespace roomcast::editor;

namespace {

struct Room {
  RoomConfig room = loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  SyntheticScene scene{room, 2};
  std::vector<CameraModel> cams = scene.cameras();

  // The crop a worker tracking the head would send: 2 x the head ellipse, clipped.
  HeadCrop crop(std::int64_t f, int c, std::int64_t time_us) const {
    cv::Mat img;
    scene.render(f, c, img);
    const CameraTruth t = scene.truth(f).cameras[static_cast<std::size_t>(c)];
    const double side = 2.0 * 2.0 * std::max(t.hx_px, t.hy_px);
    const cv::Rect want(static_cast<int>(t.x_px - side / 2), static_cast<int>(t.y_px - side / 2),
                        static_cast<int>(side), static_cast<int>(side));
    const cv::Rect r = want & cv::Rect(0, 0, img.cols, img.rows);
    HeadCrop h;
    h.camera_id = cams[static_cast<std::size_t>(c)].id;
    h.seq = static_cast<std::uint64_t>(f);
    h.capture_time_us = time_us;
    h.offset_x_px = r.x;
    h.offset_y_px = r.y;
    h.full_width_px = img.cols;
    h.full_height_px = img.rows;
    h.jpeg = std::make_shared<const std::string>(encodeJpeg(img(r), 90));
    h.head_px = cv::Point2d(t.x_px, t.y_px);
    return h;
  }
};

// Waits until the service has processed `pairs` pairs (it runs on its own thread).
HeadPoseSnapshot waitPairs(const HeadPoseService& s, std::uint64_t pairs) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  HeadPoseSnapshot snap = s.snapshot();
  while (snap.counters.pairs + snap.counters.crops_rejected < pairs &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    snap = s.snapshot();
  }
  return snap;
}

// Offers cam2's and cam3's crops of frame `f` taken 5 ms apart (the same moment), with the
// colour trackers' `views`, and waits for the service's `pairs`-th result.
HeadPoseSnapshot offerMoment(HeadPoseService& service, const Room& r, std::int64_t f,
                             std::int64_t t_us, const std::map<std::string, HeadCrop::View>& views,
                             std::uint64_t pairs) {
  HeadCrop a = r.crop(f, r.scene.cameraIndex("cam2"), t_us);
  HeadCrop b = r.crop(f, r.scene.cameraIndex("cam3"), t_us + 5'000);
  a.views = views;
  b.views = views;
  service.offer(std::move(a));
  service.offer(std::move(b));
  return waitPairs(service, pairs);
}

// A JPEG whose frame header declares width x height, with a few bytes of scan data: a hostile
// worker's head crop.
std::string craftedJpeg(int width, int height) {
  std::string j("\xFF\xD8\xFF\xC0\x00\x0B\x08", 7);
  for (int v : {height >> 8, height & 0xFF, width >> 8, width & 0xFF}) j += static_cast<char>(v);
  j += std::string("\x01\x01\x11\x00", 4);
  j += std::string("\xFF\xDA\x00\x08\x01\x01\x00\x00\x3F\x00", 10);
  j += std::string(64, '\x55');
  return j + "\xFF\xD9";
}

}  // namespace

TEST(HeadPoseService, TimePairedCropsGiveTheHeadPose) {
  Room r;
  HeadPoseService service(r.cams, {});
  service.start();
  service.setPair("cam2", "cam3");
  // 7-9 s of the path: the lecturer faces cam2 (a frontal face to acquire from), then turns.
  std::uint64_t sent = 0;
  int reliable = 0, close = 0;
  for (std::int64_t f = 200; f < 270; ++f) {
    const std::int64_t t_us = 1'000'000 + f * 33'333;
    const HeadPoseSnapshot s = offerMoment(service, r, f, t_us, {}, ++sent);
    if (!s.reliable || s.capture_time_us != t_us) continue;
    ++reliable;
    const SceneTruth truth = r.scene.truth(f);
    close += cv::norm(s.position_m - truth.head_centre_m) < 0.05;
    EXPECT_EQ(s.face_angle_deg.size(), r.cams.size());
  }
  const HeadPoseSnapshot s = service.snapshot();
  EXPECT_GE(s.counters.acquisitions, 1u) << s.last_error;
  EXPECT_GE(reliable, 40) << "of 70 pairs";
  EXPECT_GE(close, reliable * 8 / 10);
  EXPECT_EQ(s.counters.poses_rejected, 0u);
  service.stop();
  service.stop();  // twice is fine
}

// The colour trackers' views travel with the crops: views that contradict the pose (each
// camera said to see the other side of the head) leave it unreliable, and say why.
TEST(HeadPoseService, ViewsThatContradictThePoseLeaveItUnreliable) {
  Room r;
  HeadPoseService service(r.cams, {});
  service.start();
  service.setPair("cam2", "cam3");
  std::uint64_t sent = 0;
  int reliable_true = 0, reliable_wrong = 0;
  std::string why;
  for (std::int64_t f = 200; f < 260; ++f) {
    const bool wrong = f >= 240;
    const SceneTruth truth = r.scene.truth(f);
    std::map<std::string, HeadCrop::View> views;
    for (const auto& ct : truth.cameras) {
      const double a = ct.face_angle_deg;
      views[ct.camera_id].best_view = wrong ? (a < 90 ? "back" : "front")
                                            : (a < 60    ? "front"
                                               : a < 120 ? "side"
                                                         : "back");
    }
    const std::int64_t t_us = 1'000'000 + f * 33'333;
    const HeadPoseSnapshot s = offerMoment(service, r, f, t_us, views, ++sent);
    if (s.capture_time_us != t_us && s.reliable) continue;  // not this pair's result
    (wrong ? reliable_wrong : reliable_true) += s.reliable;
    if (wrong && !s.reliable && why.empty()) why = s.why_lost;  // the first: the loss
  }
  EXPECT_GE(reliable_true, 20) << "of 40 pairs";
  EXPECT_EQ(reliable_wrong, 0) << "of 20 pairs";
  EXPECT_NE(why.find("views"), std::string::npos) << why;
  service.stop();
}

TEST(HeadPoseService, CropsThatDoNotFitTheirCameraAreRejectedAndCounted) {
  Room r;
  HeadPoseService service(r.cams, {});
  service.start();
  service.setPair("cam2", "cam3");
  const int c2 = r.scene.cameraIndex("cam2"), c3 = r.scene.cameraIndex("cam3");
  HeadCrop a = r.crop(210, c2, 1'000'000), b = r.crop(210, c3, 1'000'000);
  b.full_width_px = 320;  // not the calibrated size
  service.offer(std::move(a));
  service.offer(std::move(b));
  HeadPoseSnapshot s = waitPairs(service, 1);
  EXPECT_EQ(s.counters.crops_rejected, 1u);
  EXPECT_FALSE(s.has_pose);
  // A camera outside the pair, and undecodable bytes.
  service.offer(r.crop(211, r.scene.cameraIndex("cam1"), 1'033'000));
  HeadCrop bad = r.crop(212, c2, 1'066'000), partner = r.crop(212, c3, 1'066'000);
  bad.jpeg = std::make_shared<const std::string>("\xFF\xD8 not a jpeg");
  service.offer(std::move(bad));
  service.offer(std::move(partner));
  s = waitPairs(service, 3);
  EXPECT_EQ(s.counters.crops_rejected, 3u);
  EXPECT_EQ(s.counters.pairs, 0u);
}

// A crop whose JPEG header declares 60000x60000 is refused by its header, never decoded (the
// decoder's exception used to end the service's thread, and with it the editor); so is one
// larger than its camera. Good crops after them still give a pose.
TEST(HeadPoseService, AJpegDeclaringAHugeSizeIsRejectedByItsHeaderNotDecoded) {
  Room r;
  HeadPoseService service(r.cams, {});
  service.start();
  service.setPair("cam2", "cam3");
  const int c2 = r.scene.cameraIndex("cam2"), c3 = r.scene.cameraIndex("cam3");
  HeadCrop huge = r.crop(210, c2, 1'000'000), partner = r.crop(210, c3, 1'000'000);
  huge.offset_x_px = huge.offset_y_px = 0;
  huge.jpeg = std::make_shared<const std::string>(craftedJpeg(60000, 60000));
  service.offer(std::move(huge));
  service.offer(std::move(partner));
  HeadPoseSnapshot s = waitPairs(service, 1);
  EXPECT_EQ(s.counters.crops_rejected, 1u);
  EXPECT_EQ(s.counters.images_rejected, 1u);
  EXPECT_EQ(s.counters.pairs, 0u);
  // Larger than the camera's 640x480, though small: refused by its header too.
  HeadCrop wide = r.crop(211, c2, 1'033'000), partner2 = r.crop(211, c3, 1'033'000);
  wide.offset_x_px = wide.offset_y_px = 0;
  wide.jpeg = std::make_shared<const std::string>(craftedJpeg(641, 20));
  service.offer(std::move(wide));
  service.offer(std::move(partner2));
  s = waitPairs(service, 2);
  EXPECT_EQ(s.counters.images_rejected, 2u);
  // The thread still runs: a good pair is processed.
  service.offer(r.crop(212, c2, 1'066'000));
  service.offer(r.crop(212, c3, 1'066'000));
  s = waitPairs(service, 3);
  EXPECT_EQ(s.counters.pairs, 1u);
  EXPECT_EQ(s.counters.crops_rejected, 2u);
}

TEST(HeadPosePair, TheTwoBestFrontRhoKeepTheirPlaceUnlessClearlyBeaten) {
  using Pair = std::array<std::string, 2>;
  // From nothing: the two best, sorted by id.
  EXPECT_EQ(chooseHeadPosePair({"", ""}, {{0.6, "cam3"}, {0.9, "cam2"}, {0.7, "cam1"}}),
            (Pair{"cam1", "cam2"}));
  // A member keeps its place against a camera only a little better ...
  EXPECT_EQ(chooseHeadPosePair({"cam1", "cam2"}, {{0.7, "cam1"}, {0.9, "cam2"}, {0.75, "cam3"}}),
            (Pair{"cam1", "cam2"}));
  // ... and gives it up to one better by more than the margin (the weaker member goes).
  EXPECT_EQ(chooseHeadPosePair({"cam1", "cam2"}, {{0.6, "cam1"}, {0.9, "cam2"}, {0.75, "cam3"}}),
            (Pair{"cam2", "cam3"}));
  // A member that no longer tracks is replaced by the best other camera.
  EXPECT_EQ(chooseHeadPosePair({"cam1", "cam2"}, {{0.9, "cam2"}, {0.5, "cam3"}}),
            (Pair{"cam2", "cam3"}));
  // Fewer than two tracking cameras: no pair.
  EXPECT_EQ(chooseHeadPosePair({"cam1", "cam2"}, {{0.9, "cam2"}}), (Pair{"", ""}));
  EXPECT_EQ(chooseHeadPosePair({"", ""}, {}), (Pair{"", ""}));
}

// Ingest bookkeeping: camera status, value checks, pairing reports of the same moment.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "fake_jpeg.hpp"
#include "roomcast/editor/camera_registry.hpp"

using roomcast::editor::CameraRegistry;
using roomcast::editor::CameraState;
namespace v1 = roomcast::v1;

namespace {

v1::WorkerHello hello(const std::string& id, float fps = 30) {
  v1::WorkerHello h;
  h.set_protocol_version(1);
  h.set_camera_id(id);
  h.set_width_px(640);
  h.set_height_px(480);
  h.set_fps(fps);
  return h;
}

v1::TrackReport report(const std::string& id, std::uint64_t seq, std::int64_t t_us) {
  v1::TrackReport r;
  r.set_camera_id(id);
  r.set_seq(seq);
  r.set_capture_time_us(t_us);
  r.set_status(v1::TRACK_STATUS_TRACKING);
  r.set_width_px(640);
  r.set_height_px(480);
  auto* e = r.mutable_estimate();
  e->set_x_px(320);
  e->set_y_px(200);
  e->set_hx_px(20);
  e->set_hy_px(26);
  auto* s = r.add_scores();
  s->set_view("front");
  s->set_rho(0.9f);
  s->set_rho_smoothed(0.88f);
  r.set_found_fraction(0.5f);
  return r;
}

constexpr std::int64_t kT0 = 1'700'000'000'000'000;
constexpr std::int64_t kFrame = 33'333;

}  // namespace

TEST(CameraRegistry, UnknownAndDuplicateWorkersAreRefused) {
  CameraRegistry reg({}, {"cam1", "cam2"});
  EXPECT_NE(reg.connect(hello("cam9"), kT0), "");
  EXPECT_EQ(reg.connect(hello("cam1"), kT0), "");
  EXPECT_NE(reg.connect(hello("cam1"), kT0).find("already"), std::string::npos);
  auto bad = hello("cam2");
  bad.set_fps(std::numeric_limits<float>::infinity());
  EXPECT_NE(reg.connect(bad, kT0), "");
}

TEST(CameraRegistry, StatusOnlineOfflineDegraded) {
  CameraRegistry reg({}, {"cam1", "cam2"});
  EXPECT_EQ(reg.health("cam1", kT0).state, CameraState::Offline);
  EXPECT_EQ(reg.health("cam1", kT0).reason, "never connected");
  ASSERT_EQ(reg.connect(hello("cam1"), kT0), "");
  std::int64_t t = kT0;
  for (int i = 0; i < 30; ++i, t += kFrame)
    ASSERT_EQ(reg.addReport("cam1", report("cam1", i, t), t + 5000), "");
  auto h = reg.health("cam1", t);
  EXPECT_EQ(h.state, CameraState::Online) << h.reason;
  EXPECT_NEAR(h.fps, 30, 1);
  EXPECT_NEAR(h.delay_ms_p50, 5, 0.1);
  // Silent for 2 s: offline, no reports.
  h = reg.health("cam1", t + 2'000'000);
  EXPECT_EQ(h.state, CameraState::Offline);
  EXPECT_NE(h.reason.find("no reports"), std::string::npos);
  // Late reports: degraded.
  for (int i = 30; i < 60; ++i, t += kFrame)
    reg.addReport("cam1", report("cam1", i, t), t + 400'000);
  h = reg.health("cam1", t + 400'000);
  EXPECT_EQ(h.state, CameraState::Degraded);
  EXPECT_NE(h.reason.find("late"), std::string::npos);
  // The worker's own offline reason wins.
  v1::CameraStatus st;
  st.set_state(v1::SOURCE_STATE_OFFLINE);
  st.set_reason("no device: /dev/video0");
  ASSERT_EQ(reg.addStatus("cam1", st), "");
  EXPECT_EQ(reg.health("cam1", t).reason, "no device: /dev/video0");
  reg.disconnect("cam1", "peer closed the connection");
  h = reg.health("cam1", t);
  EXPECT_EQ(h.state, CameraState::Offline);
  EXPECT_NE(h.reason.find("disconnected"), std::string::npos);
}

TEST(CameraRegistry, LossyWorkerIsDegraded) {
  CameraRegistry reg({}, {"cam1"});
  ASSERT_EQ(reg.connect(hello("cam1"), kT0), "");
  std::int64_t t = kT0;
  for (int i = 0; i < 30; ++i, t += kFrame) {
    auto r = report("cam1", i, t);
    r.set_frames_dropped(i);  // one dropped per delivered frame: 50 %
    reg.addReport("cam1", r, t);
  }
  const auto h = reg.health("cam1", t);
  EXPECT_EQ(h.state, CameraState::Degraded);
  EXPECT_NE(h.reason.find("lossy"), std::string::npos);
}

TEST(CameraRegistry, BadValuesAreRejectedAndCounted) {
  CameraRegistry reg({}, {"cam1"});
  ASSERT_EQ(reg.connect(hello("cam1"), kT0), "");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<v1::TrackReport> bad(11, report("cam1", 1, kT0));
  bad[0].mutable_estimate()->set_x_px(nan);
  bad[1].mutable_estimate()->set_hx_px(inf);
  bad[2].mutable_scores(0)->set_rho(1.7f);
  bad[3].mutable_estimate()->set_y_px(1e9f);
  bad[4].set_capture_time_us(kT0 + 3'600'000'000);  // an hour in the future
  bad[5].set_found_fraction(-2);
  bad[6].set_status(static_cast<v1::TrackStatus>(42));
  bad[7].add_hypotheses()->set_weight(nan);
  bad[8].set_person_evidence(nan);
  bad[9].set_evidence_age_s(-1);
  bad[10].set_geometry_distance_m(inf);
  for (const auto& r : bad) EXPECT_NE(reg.addReport("cam1", r, kT0), "") << r.ShortDebugString();
  EXPECT_EQ(reg.entry("cam1")->counters.reports_rejected, bad.size());
  EXPECT_EQ(reg.entry("cam1")->latest(), nullptr);  // nothing half-applied
  EXPECT_EQ(reg.addReport("cam1", report("cam1", 2, kT0), kT0), "");
  EXPECT_EQ(reg.entry("cam1")->counters.reports, 1u);

  v1::Frame f;
  f.set_kind(v1::FRAME_KIND_THUMBNAIL);
  f.set_width_px(320);
  f.set_height_px(240);
  f.set_jpeg("not a jpeg");
  EXPECT_NE(reg.addFrame("cam1", f, kT0), "");
  f.set_jpeg(fake::jpeg(320, 240, " rest"));
  EXPECT_EQ(reg.addFrame("cam1", f, kT0), "");
  ASSERT_TRUE(reg.entry("cam1")->thumbnail);
  EXPECT_EQ(reg.entry("cam1")->counters.frames_rejected, 1u);
  EXPECT_EQ(reg.rejectedTotal(), bad.size() + 1);

  // Head crops: the crop must lie inside the full frame it says it was cut from.
  v1::Frame crop = f;
  crop.set_kind(v1::FRAME_KIND_HEAD_CROP);
  crop.set_width_px(100);
  crop.set_height_px(100);
  crop.set_jpeg(fake::jpeg(100, 100));
  crop.set_full_width_px(640);
  crop.set_full_height_px(480);
  crop.set_offset_x_px(540);
  crop.set_offset_y_px(380);
  EXPECT_EQ(reg.addFrame("cam1", crop, kT0), "");
  EXPECT_EQ(reg.entry("cam1")->counters.head_crops, 1u);
  crop.set_offset_x_px(541);  // one pixel past the right edge
  EXPECT_NE(reg.addFrame("cam1", crop, kT0).find("outside"), std::string::npos);
  crop.set_offset_x_px(0);
  crop.set_full_height_px(0);
  EXPECT_NE(reg.addFrame("cam1", crop, kT0), "");
  crop.set_full_height_px(480);
  crop.set_offset_y_px(0xFFFFFFFFu);  // no wrap-around
  EXPECT_NE(reg.addFrame("cam1", crop, kT0), "");
  EXPECT_EQ(reg.entry("cam1")->counters.frames_rejected, 4u);
  EXPECT_EQ(reg.entry("cam1")->counters.head_crops, 1u);
}

// Every image's JPEG header is read before anything decodes or relays it: a size other than
// the frame's, larger than the camera's hello, or beyond max_image_pixels is rejected and
// counted, and the camera's latest frame stays the last good one.
TEST(CameraRegistry, ImagesAreCheckedByTheirJpegHeaderNeverDecoded) {
  CameraRegistry::Params params;
  params.max_image_pixels = 1'000'000;
  CameraRegistry reg(params, {"cam1", "cam2"});
  ASSERT_EQ(reg.connect(hello("cam1"), kT0), "");  // 640x480
  v1::Frame f;
  f.set_kind(v1::FRAME_KIND_FULL);
  f.set_seq(1);
  f.set_width_px(640);
  f.set_height_px(480);
  f.set_jpeg(fake::jpeg(640, 480, "good"));
  ASSERT_EQ(reg.addFrame("cam1", f, kT0), "");
  const auto good = reg.entry("cam1")->full->jpeg;

  auto refused = [&](const v1::Frame& frame, const std::string& why) {
    const std::string err = reg.addFrame("cam1", frame, kT0);
    EXPECT_NE(err.find(why), std::string::npos) << err;
  };
  v1::Frame huge = f;
  huge.set_jpeg(fake::jpeg(60000, 60000));
  refused(huge, "60000x60000, larger than 640x480 (the camera's announced size)");
  v1::Frame wider = f;
  wider.set_width_px(641);
  wider.set_jpeg(fake::jpeg(641, 480));
  refused(wider, "641x480, larger than 640x480");
  v1::Frame lying = f;
  lying.set_jpeg(fake::jpeg(320, 480));
  refused(lying, "declares 320x480, the frame says 640x480");
  v1::Frame broken = f;
  broken.set_jpeg(std::string("\xFF\xD8\xFF\xC0\x00\x0B", 6));
  refused(broken, "unreadable JPEG header");
  v1::Frame thumb = f;
  thumb.set_kind(v1::FRAME_KIND_THUMBNAIL);
  thumb.set_width_px(320);
  thumb.set_height_px(240);
  thumb.set_jpeg(fake::jpeg(320, 241));
  refused(thumb, "declares 320x241, the frame says 320x240");
  v1::Frame crop = f;
  crop.set_kind(v1::FRAME_KIND_HEAD_CROP);
  crop.set_width_px(100);
  crop.set_height_px(100);
  crop.set_full_width_px(1280);
  crop.set_full_height_px(960);
  crop.set_jpeg(fake::jpeg(100, 100));
  refused(crop, "head crop of a 1280x960 frame, larger than the camera's announced 640x480");
  const auto& c = reg.entry("cam1")->counters;
  EXPECT_EQ(c.images_rejected, 6u);
  EXPECT_EQ(c.frames_rejected, 6u);
  EXPECT_EQ(c.full_frames, 1u);
  EXPECT_EQ(c.thumbnails, 0u);
  EXPECT_EQ(c.head_crops, 0u);
  EXPECT_EQ(reg.entry("cam1")->full->jpeg, good);  // nothing relayed of a refused image

  // A camera announcing more than max_image_pixels: its images are still bounded by it.
  v1::WorkerHello big = hello("cam2");
  big.set_width_px(4096);
  big.set_height_px(4096);
  ASSERT_EQ(reg.connect(big, kT0), "");
  v1::Frame large = f;
  large.set_width_px(2000);
  large.set_height_px(1000);
  large.set_jpeg(fake::jpeg(2000, 1000));
  const std::string err = reg.addFrame("cam2", large, kT0);
  EXPECT_NE(err.find("more than the maximum 1000000"), std::string::npos) << err;
  EXPECT_EQ(reg.entry("cam2")->counters.images_rejected, 1u);
  large.set_width_px(1000);
  large.set_jpeg(fake::jpeg(1000, 1000));
  EXPECT_EQ(reg.addFrame("cam2", large, kT0), "");
}

TEST(CameraRegistry, PairsReportsOfTheSameMoment) {
  CameraRegistry reg({}, {"cam1", "cam2", "cam3"});
  for (const char* id : {"cam1", "cam2", "cam3"}) ASSERT_EQ(reg.connect(hello(id), kT0), "");
  // Three unsynchronised cameras at 30 fps, offset by 0, 11 and 22 ms.
  for (int i = 0; i < 60; ++i) {
    reg.addReport("cam1", report("cam1", i, kT0 + i * kFrame), kT0 + i * kFrame);
    reg.addReport("cam2", report("cam2", i, kT0 + 11'000 + i * kFrame), kT0 + i * kFrame);
    if (i < 30)
      reg.addReport("cam3", report("cam3", i, kT0 + 22'000 + i * kFrame), kT0 + i * kFrame);
  }
  const std::int64_t ref = kT0 + 50 * kFrame + 5000;
  const auto moment = reg.momentAt(ref, 17'000);
  ASSERT_EQ(moment.size(), 2u);  // cam3 stopped long ago: not of this moment
  for (const auto* r : moment) EXPECT_LE(std::abs(r->capture_time_us() - ref), 17'000);
  EXPECT_EQ(moment[0]->seq(), 50u);
  EXPECT_EQ(moment[1]->seq(), 50u);  // cam2's frame 50 is 6 ms after ref, frame 49 27 ms before
  EXPECT_EQ(reg.newestCaptureUs(), kT0 + 11'000 + 59 * kFrame);
}

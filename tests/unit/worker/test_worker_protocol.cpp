// What the worker accepts from the editor, the authentication proofs and the report line.
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "roomcast/tracking/model_io.hpp"
#include "roomcast/worker/worker_protocol.hpp"

using namespace roomcast;
using namespace roomcast::worker;

namespace {

v1::TargetModel uniformModel(const std::string& view, unsigned bins = 8) {
  v1::TargetModel m;
  m.set_view(view);
  m.set_bins_c0(bins);
  m.set_bins_c1(bins);
  m.set_bins_c2(bins);
  m.set_color_space("bgr");
  for (unsigned i = 0; i < bins * bins * bins; ++i)
    m.add_histogram(1.0f / static_cast<float>(bins * bins * bins));
  return m;
}

v1::WorkerConfig config() {
  v1::WorkerConfig c;
  c.set_camera_id("cam1");
  *c.mutable_tracker() = tracking::toProto(tracking::Tracker::Params{});
  *c.add_models() = uniformModel("front");
  *c.add_models() = uniformModel("back");
  c.set_thumbnail_width_px(320);
  c.set_thumbnail_fps(4);
  c.set_jpeg_quality(80);
  return c;
}

}  // namespace

TEST(WorkerProtocol, AcceptsAGoodConfig) {
  EXPECT_EQ(checkWorkerConfig(config(), "cam1"), "");
  v1::WorkerConfig no_models = config();
  no_models.clear_models();
  EXPECT_EQ(checkWorkerConfig(no_models, "cam1"), "");  // models may come later
  tracking::Tracker::Params params;
  std::vector<tracking::TargetModel> models;
  std::string error;
  ASSERT_TRUE(trackerSetupFromConfig(config(), params, models, error)) << error;
  ASSERT_EQ(models.size(), 2u);
  EXPECT_EQ(models[1].view, "back");
}

TEST(WorkerProtocol, RejectsConfigsTheTrackerCannotUse) {
  EXPECT_NE(checkWorkerConfig(config(), "cam2").find("for camera 'cam1'"), std::string::npos);
  auto c = config();
  c.mutable_models(1)->mutable_histogram()->RemoveLast();
  EXPECT_NE(checkWorkerConfig(c, "cam1").find("back"), std::string::npos)
      << checkWorkerConfig(c, "cam1");
  c = config();
  *c.mutable_models(0) = uniformModel("front", 16);  // another bin layout than the tracker's
  EXPECT_NE(checkWorkerConfig(c, "cam1"), "");
  c = config();
  c.mutable_tracker()->set_weight_sigma(std::nanf(""));
  EXPECT_NE(checkWorkerConfig(c, "cam1").find("NaN"), std::string::npos);
  c = config();
  c.set_thumbnail_fps(-1);
  EXPECT_NE(checkWorkerConfig(c, "cam1"), "");
  c = config();
  c.set_calibration_yaml("not: [a, calibration");
  EXPECT_NE(checkWorkerConfig(c, "cam1").find("calibration"), std::string::npos);
}

TEST(WorkerProtocol, ChecksReinitHints) {
  v1::ReinitHint line;
  line.set_kind(v1::ReinitHint::KIND_LINE);
  line.set_line_a(0.6);
  line.set_line_b(0.8);
  line.set_line_c(-100);
  line.set_line_sigma_px(6);
  line.set_fraction(0.3f);
  EXPECT_EQ(checkReinitHint(line), "");
  auto bad = line;
  bad.set_line_c(std::nan(""));
  EXPECT_NE(checkReinitHint(bad), "");
  bad = line;
  bad.set_line_a(0);
  bad.set_line_b(0);
  EXPECT_NE(checkReinitHint(bad).find("degenerate"), std::string::npos);
  bad = line;
  bad.set_fraction(1.5f);
  EXPECT_NE(checkReinitHint(bad).find("fraction"), std::string::npos);
  bad = line;
  bad.set_kind(v1::ReinitHint::KIND_UNSPECIFIED);
  EXPECT_NE(checkReinitHint(bad), "");

  v1::ReinitHint point;
  point.set_kind(v1::ReinitHint::KIND_POINT);
  point.set_x_px(100);
  point.set_y_px(80);
  point.set_cov_xx(25);
  point.set_cov_yy(16);
  point.set_cov_xy(4);
  point.set_fraction(0.5f);
  EXPECT_EQ(checkReinitHint(point), "");
  point.set_cov_xy(100);  // |xy| > sqrt(xx yy): not positive semi-definite
  EXPECT_NE(checkReinitHint(point).find("semi-definite"), std::string::npos);
  point.set_cov_xy(0);
  point.set_x_px(std::numeric_limits<float>::infinity());
  EXPECT_NE(checkReinitHint(point), "");
}

TEST(WorkerProtocol, ChecksStreamControl) {
  v1::StreamControl c;
  c.set_full_frames(true);
  EXPECT_EQ(checkStreamControl(c), "");
  c.set_max_fps(std::nanf(""));
  EXPECT_NE(checkStreamControl(c), "");
  c.set_max_fps(10);
  c.set_jpeg_quality(101);
  EXPECT_NE(checkStreamControl(c), "");
  c.set_jpeg_quality(80);
  c.set_head_crops(true);
  c.set_head_crop_fps(15);
  c.set_head_crop_scale(2);
  EXPECT_EQ(checkStreamControl(c), "");
  c.set_head_crop_scale(9);
  EXPECT_NE(checkStreamControl(c).find("head_crop_scale"), std::string::npos);
  c.set_head_crop_scale(2);
  c.set_head_crop_fps(std::nanf(""));
  EXPECT_NE(checkStreamControl(c).find("head_crop_fps"), std::string::npos);
}

TEST(WorkerProtocol, AuthProofsBindEveryInput) {
  const std::string key = "room secret", nonce(32, 'n'), counter(32, 'c');
  const std::string mac = workerAuthMac(key, "worker", "cam1", nonce, counter);
  EXPECT_EQ(mac.size(), 32u);
  EXPECT_EQ(mac, workerAuthMac(key, "worker", "cam1", nonce, counter));
  EXPECT_NE(mac, workerAuthMac("other", "worker", "cam1", nonce, counter));
  EXPECT_NE(mac, workerAuthMac(key, "handheld", "cam1", nonce, counter));
  EXPECT_NE(mac, workerAuthMac(key, "worker", "cam2", nonce, counter));
  EXPECT_NE(mac, workerAuthMac(key, "worker", "cam1", counter, nonce));
  // The editor's proof is domain-separated from the worker's.
  EXPECT_NE(editorAuthMac(key, "cam1", counter, nonce),
            workerAuthMac(key, "", "cam1", counter, nonce));
  EXPECT_NE(randomBytes(32), randomBytes(32));
}

TEST(WorkerProtocol, ReportLineHasTheStandaloneFields) {
  v1::TrackReport r;
  r.set_seq(17);
  r.set_status(v1::TRACK_STATUS_TRACKING);
  r.mutable_estimate()->set_x_px(320.25f);
  r.mutable_estimate()->set_y_px(180.5f);
  r.mutable_estimate()->set_hx_px(22);
  r.mutable_estimate()->set_hy_px(28);
  auto* s = r.add_scores();
  s->set_view("front");
  s->set_rho(0.8123f);
  s = r.add_scores();
  s->set_view("side");
  s->set_rho(0.3f);
  r.set_best_view("front");
  r.set_processing_ms(0.734f);
  const auto j = nlohmann::json::parse(reportJson(r, 1000, 5000, true));
  EXPECT_EQ(j["seq"], 17);
  EXPECT_EQ(j["status"], "tracking");
  EXPECT_DOUBLE_EQ(j["x"].get<double>(), 320.25);
  EXPECT_DOUBLE_EQ(j["y"].get<double>(), 180.5);
  EXPECT_DOUBLE_EQ(j["hx"].get<double>(), 22);
  EXPECT_DOUBLE_EQ(j["hy"].get<double>(), 28);
  EXPECT_DOUBLE_EQ(j["rho"]["front"].get<double>(), 0.8123);
  EXPECT_DOUBLE_EQ(j["rho"]["side"].get<double>(), 0.3);
  EXPECT_EQ(j["best_view"], "front");
  EXPECT_DOUBLE_EQ(j["update_ms"].get<double>(), 0.734);
  EXPECT_EQ(j["capture_time_us"], 1000);
  EXPECT_EQ(j["editor_time_us"], 5000);
  const auto idle = nlohmann::json::parse(reportJson(v1::TrackReport{}, 1, std::nullopt, false));
  EXPECT_EQ(idle["status"], "idle");
  EXPECT_FALSE(idle.contains("editor_time_us"));
}

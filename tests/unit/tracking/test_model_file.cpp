// Target-model files (FileStorage YAML) and the conversions to the room file and the wire.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "blob_scene.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/tracking/model_file.hpp"
#include "roomcast/tracking/model_io.hpp"

using namespace roomcast::tracking;

TEST(ModelFile, RoundTripKeepsEveryModel) {
  std::vector<TargetModel> models{blob::model("front"), blob::model("back", true)};
  const std::string text = modelsToYaml(models);
  EXPECT_NE(text.find("roomcast-target-models"), std::string::npos);
  const std::vector<TargetModel> back = modelsFromYaml(text, "mem");
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].view, models[i].view);
    EXPECT_EQ(back[i].layout, models[i].layout);
    EXPECT_DOUBLE_EQ(back[i].hx_px, models[i].hx_px);
    ASSERT_EQ(back[i].histogram.size(), 512u);
    EXPECT_NEAR(bhattacharyya(back[i].histogram, models[i].histogram), 1.0, 1e-6);
  }
  // Through a real file.
  const auto path = std::filesystem::temp_directory_path() /
                    ("roomcast_models_" + std::to_string(::getpid()) + ".yml");
  saveModelFile(path.string(), models);
  const auto loaded = loadModelFile(path.string());
  std::filesystem::remove(path);
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded[1].view, "back");
  // And the tracker accepts them.
  EXPECT_EQ(Tracker::validate({}, loaded), "");
}

TEST(ModelFile, BadFilesAndMismatchedLayoutsAreClearErrors) {
  EXPECT_THROW(loadModelFile("/nonexistent/person.yml"), ModelFileError);
  EXPECT_THROW(modelsFromYaml("this: [is not", "x.yml"), ModelFileError);
  EXPECT_THROW(modelsFromYaml("%YAML:1.0\n---\nformat: other\n", "x.yml"), ModelFileError);
  // A model written with 16 bins per channel loads, but a default tracker refuses it.
  TargetModel m16;
  blob::Scene scene;
  ASSERT_TRUE(makeTargetModel("front", scene.frame(0), blob::pathAt(0, scene.size),
                              HistogramLayout{16, 16, 16, ColorSpace::Bgr}, m16));
  const auto loaded = modelsFromYaml(modelsToYaml({m16}), "p16.yml");
  ASSERT_EQ(loaded[0].histogram.size(), 4096u);
  const std::string err = Tracker::validate({}, loaded);
  EXPECT_NE(err.find("16x16x16 bgr"), std::string::npos) << err;
  // A histogram whose size does not fit its own bins names the model.
  std::string text = modelsToYaml({blob::model("front")});
  const auto at = text.find("bins:");
  ASSERT_NE(at, std::string::npos);
  text.replace(text.find('8', at), 1, "4");
  try {
    modelsFromYaml(text, "bad.yml");
    FAIL();
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yml: models[0]"), std::string::npos) << e.what();
  }
}

TEST(Conversions, RoomFileAndWireParameters) {
  roomcast::TrackerSection s;
  s.num_particles = 321;
  s.bins_per_channel = 6;
  s.color_space = "hsv";
  s.adapt_alpha = 0.05;
  s.adapt_front = true;
  s.similarity_smoothing = 0.5;
  // The room file reaches the tracker through the wire's form (float), as an editor sends it.
  const Tracker::Params p = paramsFromSection(s);
  EXPECT_EQ(p.num_particles, 321);
  EXPECT_EQ(p.layout, (HistogramLayout{6, 6, 6, ColorSpace::Hsv}));
  EXPECT_FLOAT_EQ(static_cast<float>(p.adapt_alpha), 0.05f);
  EXPECT_TRUE(p.adapt_front);
  const Tracker::Params q = paramsFromProto(toProto(p));
  EXPECT_EQ(q.num_particles, 321);
  EXPECT_EQ(q.layout, p.layout);
  EXPECT_NEAR(q.weight_sigma, p.weight_sigma, 1e-6);
  EXPECT_NEAR(q.noise_scale_rate, p.noise_scale_rate, 1e-6);
  EXPECT_NEAR(q.similarity_smoothing, 0.5, 1e-6);
  EXPECT_TRUE(q.adapt_front);
  // The room file's defaults are the tracker's defaults.
  const Tracker::Params d = paramsFromSection(roomcast::TrackerSection{});
  EXPECT_EQ(d.num_particles, Tracker::Params{}.num_particles);
  EXPECT_EQ(d.layout, HistogramLayout{});
}

TEST(Conversions, TargetModelAndReportOnTheWire) {
  const TargetModel m = blob::model("side");
  TargetModel back;
  std::string err;
  ASSERT_TRUE(fromProto(toProto(m), back, &err)) << err;
  EXPECT_EQ(back.view, "side");
  EXPECT_NEAR(bhattacharyya(back.histogram, m.histogram), 1.0, 1e-6);
  roomcast::v1::TargetModel wrong = toProto(m);
  wrong.mutable_histogram()->RemoveLast();
  EXPECT_FALSE(fromProto(wrong, back, &err));
  EXPECT_NE(err.find("511"), std::string::npos) << err;
  wrong = toProto(m);
  wrong.set_color_space("lab");
  EXPECT_FALSE(fromProto(wrong, back, &err));

  // The enrolled size and grey template travel too (a worker fed by the editor bounds its
  // scale and takes its template from them); bad values are rejected, not trusted.
  TargetModel sized = m;
  sized.hx_px = 21.5;
  sized.hy_px = 27.25;
  sized.grey_template.assign(kTemplateSize, 0.f);
  sized.grey_template[0] = 0.5f;
  sized.grey_template[1] = -0.5f;
  ASSERT_TRUE(fromProto(toProto(sized), back, &err)) << err;
  EXPECT_DOUBLE_EQ(back.hx_px, 21.5);
  EXPECT_DOUBLE_EQ(back.hy_px, 27.25);
  EXPECT_EQ(back.grey_template, sized.grey_template);
  wrong = toProto(sized);
  wrong.set_hy_px(std::nanf(""));
  EXPECT_FALSE(fromProto(wrong, back, &err));
  EXPECT_NE(err.find("half axes"), std::string::npos) << err;
  wrong = toProto(sized);
  wrong.set_hx_px(-1.f);
  EXPECT_FALSE(fromProto(wrong, back, &err));
  wrong = toProto(sized);
  wrong.mutable_grey_template()->RemoveLast();
  EXPECT_FALSE(fromProto(wrong, back, &err));
  EXPECT_NE(err.find("grey template"), std::string::npos) << err;
  wrong = toProto(sized);
  wrong.set_grey_template(3, std::numeric_limits<float>::infinity());
  EXPECT_FALSE(fromProto(wrong, back, &err));

  TrackResult r;
  r.status = TrackStatus::Lost;
  r.estimate = {10, 20, 1, 2, 5, 6, 0.01};
  r.hypotheses = {{10, 20, 5, 6, 0.7, 0.8}, {50, 60, 5, 6, 0.2, 0.4}};
  r.scores = {{"front", 0.7, 0.65, 0.5}, {"back", 0.3, 0.35, 0.4}};
  r.best_view = "front";
  r.threshold = 0.5;
  r.found_fraction = 0.05;
  r.hint_applied = true;
  roomcast::v1::TrackReport report;
  fillReport(r, report);
  EXPECT_EQ(report.status(), roomcast::v1::TRACK_STATUS_LOST);
  EXPECT_FLOAT_EQ(report.estimate().y_px(), 20.f);
  ASSERT_EQ(report.hypotheses_size(), 2);
  EXPECT_FLOAT_EQ(report.hypotheses(1).weight(), 0.2f);
  ASSERT_EQ(report.scores_size(), 2);
  EXPECT_EQ(report.scores(1).view(), "back");
  EXPECT_FLOAT_EQ(report.scores(0).rho_smoothed(), 0.65f);
  EXPECT_EQ(report.best_view(), "front");
  EXPECT_TRUE(report.hint_applied());
}

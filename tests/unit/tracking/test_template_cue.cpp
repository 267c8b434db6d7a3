// The template cue (template_weight): a grey NCC template of the target per view, on top of
// the colour score while tracking. Colour alone has no layout and follows the exposure; the
// template sees the layout and ignores gain and offset. Also: the new tracker keys travel
// through the room file and TrackerParams, and the cue alone (TemplateCue: which template a
// view starts from, when one is taken and how it adapts).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "blob_scene.hpp"
#include "roomcast/common/room_config.hpp"
#include "roomcast/tracking/model_io.hpp"
#include "roomcast/tracking/template_cue.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {

const cv::Size kSize{320, 240};
const Ellipse kTarget{100, 120, 16, 22};
const Ellipse kLookAlike{230, 110, 16, 22};

// A two-colour target, left half red, right half blue, and (`look_alike`) the same colours
// split top/bottom: the same colour histogram, another layout. `shadow` darkens the lower
// part of the target (a shadow, a hand): some of its colours move to other bins, its layout
// stays.
cv::Mat frame(cv::RNG& rng, bool shadow, bool look_alike = true) {
  cv::Mat img = blob::background(kSize, 7);
  auto draw = [&](const Ellipse& e, bool vertical) {
    const cv::Scalar red(40, 40, 150), blue(150, 60, 40);
    const cv::Point c(cvRound(e.x), cvRound(e.y));
    const cv::Size axes(cvRound(e.hx), cvRound(e.hy));
    cv::ellipse(img, c, axes, 0, 0, 360, red, cv::FILLED);
    if (vertical)
      cv::ellipse(img, c, axes, 0, -90, 90, blue, cv::FILLED);  // right half
    else
      cv::ellipse(img, c, axes, 0, 0, 180, blue, cv::FILLED);  // bottom half
  };
  draw(kTarget, true);
  if (shadow) {
    const cv::Rect low(cvRound(kTarget.x - kTarget.hx), cvRound(kTarget.y + 0.3 * kTarget.hy),
                       cvRound(2 * kTarget.hx) + 1, cvRound(0.7 * kTarget.hy) + 1);
    img(low) *= 0.85;
  }
  if (look_alike) draw(kLookAlike, false);
  blob::addNoise(img, rng);
  return img;
}

TargetModel model() {
  cv::RNG rng(99);
  TargetModel m;
  EXPECT_TRUE(makeTargetModel("front", frame(rng, false, false), kTarget, {}, m));
  return m;
}

// Frames (of 60) after the first 20 (the shadow falls on frame 10) where E[S] is within 6 px of the
// target.
int framesOnTarget(double template_weight, std::uint64_t seed) {
  Tracker::Params p;
  p.template_weight = template_weight;
  // A static head from the first frame is background to the motion evidence cue (a chair
  // would be): this tests the other cues alone, so that one is off.
  p.motion_evidence_width_px = 0;
  p.seed = seed;
  auto t = Tracker::create(p, {model()});
  EXPECT_TRUE(t->initAround({kTarget}, 2.0));
  cv::RNG rng(5);
  t->update(frame(rng, false));  // start-up frame, target as enrolled
  int on = 0;
  for (int i = 1; i < 60; ++i) {
    const TrackResult r = t->update(frame(rng, i >= 10));  // the shadow from frame 10
    if (i >= 20 && std::hypot(r.estimate.x - kTarget.x, r.estimate.y - kTarget.y) < 6.0) ++on;
  }
  return on;
}

}  // namespace

TEST(TemplateCue, HoldsTheTargetWhoseColoursChangedAgainstALookAlikeOfTheModelsColours) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    // Colour alone: the look-alike (the model's colours, another layout) outscores the
    // target whose exposure changed, and the filter moves over.
    EXPECT_LT(framesOnTarget(0.0, seed), 20);
    // With the template: the layout keeps it on the target (a frame may wander by 6 px).
    EXPECT_GE(framesOnTarget(1.0, seed), 36);
  }
}

TEST(TemplateCue, EnrolmentStoresTheBoxsGreyTemplateAndTheModelFileKeepsIt) {
  const TargetModel m = model();
  ASSERT_EQ(m.grey_template.size(), static_cast<std::size_t>(kTemplateSize));
  double sum = 0, ss = 0;
  for (float v : m.grey_template) {
    sum += v;
    ss += v * v;
  }
  EXPECT_NEAR(sum, 0.0, 1e-3);
  EXPECT_NEAR(ss, 1.0, 1e-3);

  const std::vector<TargetModel> back = modelsFromYaml(modelsToYaml({m}), "mem.yml");
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].grey_template.size(), m.grey_template.size());
  for (std::size_t i = 0; i < m.grey_template.size(); ++i)
    EXPECT_NEAR(back[0].grey_template[i], m.grey_template[i], 1e-6);

  // A file from before the template existed still loads, without one.
  TargetModel old = m;
  old.grey_template.clear();
  EXPECT_TRUE(modelsFromYaml(modelsToYaml({old}), "old.yml")[0].grey_template.empty());
  // Averaging keeps a zero-mean, unit-norm template; a wrong size is a clear error.
  const TargetModel avg = averageModels({m, old, m});
  ASSERT_EQ(avg.grey_template.size(), m.grey_template.size());
  EXPECT_NEAR(avg.grey_template[7], m.grey_template[7], 1e-5);
  TargetModel bad = m;
  bad.grey_template.resize(10);
  EXPECT_NE(checkModel(bad, m.layout).find("grey template"), std::string::npos);
  // A flat box has no template.
  TargetModel flat;
  ASSERT_TRUE(
      makeTargetModel("front", cv::Mat(kSize, CV_8UC3, cv::Scalar(90, 90, 90)), kTarget, {}, flat));
  EXPECT_TRUE(flat.grey_template.empty());
}

// Found by search (no initAround) while the target is in shadow from the first frame: colour
// alone settles on a look-alike (the model's colours, bright over dark on the target, dark
// beside bright on the look-alike), and a template taken there at run time holds it; the
// enrolled template knows the target's grey layout and brings the filter back to it.
cv::Mat splitFrame(cv::RNG& rng, bool shadow) {
  cv::Mat img = blob::background(kSize, 7);
  const cv::Scalar light(150, 170, 210), dark(50, 40, 40);
  auto draw = [&](const Ellipse& e, bool top_bottom, double gain) {
    const cv::Point c(cvRound(e.x), cvRound(e.y));
    const cv::Size axes(cvRound(e.hx), cvRound(e.hy));
    cv::ellipse(img, c, axes, 0, 0, 360, light * gain, cv::FILLED);
    cv::ellipse(img, c, axes, 0, top_bottom ? 0 : -90, top_bottom ? 180 : 90, dark * gain,
                cv::FILLED);
  };
  draw(kTarget, true, shadow ? 0.8 : 1.0);
  if (shadow) draw(kLookAlike, false, 1.0);
  blob::addNoise(img, rng);
  return img;
}

static int framesOnTargetFoundBySearch(bool use_enrolled, std::uint64_t seed) {
  cv::RNG enrol_rng(99);
  TargetModel m;
  EXPECT_TRUE(makeTargetModel("front", splitFrame(enrol_rng, false), kTarget, {}, m));
  Tracker::Params p;
  p.template_weight = 1.0;
  p.template_use_enrolled = use_enrolled;
  // A static head from the first frame is background to the motion evidence cue (a chair
  // would be): this tests the other cues alone, so that one is off.
  p.motion_evidence_width_px = 0;
  p.seed = seed;
  auto t = Tracker::create(p, {m});
  cv::RNG rng(5);
  int on = 0;
  for (int i = 0; i < 80; ++i) {
    const TrackResult r = t->update(splitFrame(rng, true));
    if (i >= 40 && std::hypot(r.estimate.x - kTarget.x, r.estimate.y - kTarget.y) < 6.0) ++on;
  }
  return on;
}

TEST(TemplateCue, EnrolledTemplateFindsTheTargetThatColourAloneMissed) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const int runtime = framesOnTargetFoundBySearch(false, seed);
    const int enrolled = framesOnTargetFoundBySearch(true, seed);
    std::printf("seed %d: on target %d (run-time template) / %d (enrolled) of 40\n",
                static_cast<int>(seed), runtime, enrolled);
    EXPECT_LT(runtime, 20);
    EXPECT_GE(enrolled, 30);
  }
}

TEST(TemplateCue, OffByDefaultAndChangesNothingWhenOff) {
  EXPECT_EQ(Tracker::Params{}.template_weight, 0.0);
  Tracker::Params p;
  p.template_weight = -0.1;
  EXPECT_NE(Tracker::validate(p, {model()}), "");
  p.template_weight = 1.0;
  p.template_adapt_alpha = 1.5;
  EXPECT_NE(Tracker::validate(p, {model()}), "");
}

TEST(TemplateCue, KeysTravelThroughTheRoomFileAndTrackerParams) {
  const std::string yaml =
      "cameras:\n  - id: a\ntracker:\n  template_weight: 0.7\n  template_adapt_alpha: 0.05\n"
      "  template_adapt_min_ncc: 0.4\n  surround_background_weight: 0.3\n"
      "  surround_scale: 1.6\n  background_weighting: 0.2\n  background_scale: 2.5\n"
      "  search_proposal_fraction: 0.6\n  proposal_step_px: 8\n";
  const roomcast::RoomConfig room = roomcast::parseRoomConfig(yaml, "room.yaml");
  const Tracker::Params p = paramsFromSection(room.tracker);
  EXPECT_FLOAT_EQ(static_cast<float>(p.template_weight), 0.7f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.template_adapt_alpha), 0.05f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.template_adapt_min_ncc), 0.4f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.surround_background_weight), 0.3f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.surround_scale), 1.6f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.background_weighting), 0.2f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.background_scale), 2.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(p.search_proposal_fraction), 0.6f);
  EXPECT_EQ(p.proposal_step_px, 8);

  const Tracker::Params q = paramsFromProto(toProto(p));
  EXPECT_FLOAT_EQ(static_cast<float>(q.template_weight), 0.7f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.template_adapt_alpha), 0.05f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.template_adapt_min_ncc), 0.4f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.surround_background_weight), 0.3f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.surround_scale), 1.6f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.background_weighting), 0.2f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.background_scale), 2.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(q.search_proposal_fraction), 0.6f);
  EXPECT_EQ(q.proposal_step_px, 8);

  // An editor that does not send them (older): the tracker's defaults, not 0.
  const Tracker::Params d = paramsFromProto(roomcast::v1::TrackerParams{});
  EXPECT_DOUBLE_EQ(d.surround_background_weight, Tracker::Params{}.surround_background_weight);
  EXPECT_DOUBLE_EQ(d.search_proposal_fraction, Tracker::Params{}.search_proposal_fraction);
  EXPECT_EQ(d.proposal_step_px, Tracker::Params{}.proposal_step_px);
  EXPECT_DOUBLE_EQ(d.template_adapt_alpha, Tracker::Params{}.template_adapt_alpha);
}

TEST(TemplateCue, RoomFileErrorsNameFileLineAndKey) {
  const std::string yaml = "cameras:\n  - id: a\ntracker:\n  template_weight: 20\n";
  try {
    roomcast::parseRoomConfig(yaml, "room.yaml");
    FAIL() << "accepted template_weight 20";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("room.yaml:4: tracker.template_weight"), std::string::npos)
        << e.what();
  }
}

namespace {

cv::Mat greyFrame(cv::RNG& rng, bool shadow) {
  cv::Mat grey;
  cv::cvtColor(frame(rng, shadow, false), grey, cv::COLOR_BGR2GRAY);
  return grey;
}

}  // namespace

TEST(TemplateCueAlone, StartsFromTheEnrolledTemplateUnlessToldNot) {
  const TargetModel m = model();
  ASSERT_EQ(static_cast<int>(m.grey_template.size()), kTemplateSize);
  Tracker::Params p;
  p.template_weight = 1.0;
  TemplateCue cue(p);
  EXPECT_TRUE(cue.enabled());
  cue.seed({m});
  ASSERT_TRUE(cue.anyTemplate());
  EXPECT_EQ(cue.templateOf(0), m.grey_template);
  // The enrolled patch matches itself.
  cv::RNG rng(99);
  ASSERT_TRUE(cue.samplePatch(greyFrame(rng, false), kTarget));
  EXPECT_GT(cue.patchNcc(0), 0.95);
  p.template_use_enrolled = false;
  TemplateCue own(p);
  own.seed({m});
  EXPECT_FALSE(own.anyTemplate());
  EXPECT_FALSE(own.hasTemplate(0));
}

TEST(TemplateCueAlone, TakesAViewsTemplateFromTheInitEllipseOrWhileTracking) {
  TargetModel m = model();
  m.grey_template.clear();  // an older model file
  Tracker::Params p;
  p.template_weight = 1.0;
  cv::RNG rng(3);
  const cv::Mat grey = greyFrame(rng, false);
  const Ellipse off{kTarget.x + 40, kTarget.y, kTarget.hx, kTarget.hy};

  TemplateCue cue(p);
  // Searching, no init ellipse: nothing to take.
  EXPECT_EQ(cue.update(grey, {m}, 0, false, kTarget, nullptr), 0.0);
  EXPECT_FALSE(cue.hasTemplate(0));
  // The frame initAround() starts on: from the init ellipse, not the estimate.
  cue.takeFromInitNext(true);
  EXPECT_EQ(cue.update(grey, {m}, 0, false, off, &kTarget), 1.0);
  ASSERT_TRUE(cue.hasTemplate(0));
  EXPECT_GT(cue.update(grey, {m}, 0, true, kTarget, &kTarget), 0.95);
  EXPECT_LT(cue.update(grey, {m}, 0, true, off, &kTarget), 0.5);

  // While tracking, from the estimate; clear() forgets it.
  TemplateCue later(p);
  EXPECT_EQ(later.update(grey, {m}, 0, true, kTarget, nullptr), 1.0);
  EXPECT_TRUE(later.hasTemplate(0));
  later.clear();
  later.seed({m});
  EXPECT_FALSE(later.anyTemplate());
}

TEST(TemplateCueAlone, AdaptsTowardsTheEstimateWhileItMatches) {
  TargetModel m = model();
  Tracker::Params p;
  p.template_weight = 1.0;
  p.template_adapt_alpha = 0.5;
  TemplateCue cue(p);
  cv::RNG rng(4);
  const cv::Mat shadowed = greyFrame(rng, true);
  const double first = cue.update(shadowed, {m}, 0, true, kTarget, nullptr);
  const double second = cue.update(shadowed, {m}, 0, true, kTarget, nullptr);
  EXPECT_GT(second, first);  // half-way to the shadowed patch
  // Not while searching.
  TemplateCue fixed(p);
  const double a = fixed.update(shadowed, {m}, 0, false, kTarget, nullptr);
  EXPECT_EQ(fixed.update(shadowed, {m}, 0, false, kTarget, nullptr), a);
  // Off: nothing.
  TemplateCue off(Tracker::Params{});
  EXPECT_FALSE(off.enabled());
  EXPECT_EQ(off.update(shadowed, {m}, 0, true, kTarget, nullptr), 0.0);
}

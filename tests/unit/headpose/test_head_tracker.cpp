// Head-pose tracking on the synthetic classroom: manual acquisition from the ground-truth
// image points, then tracking with feature templates; bad input; loss and recovery.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "roomcast/common/room_config.hpp"
#include "roomcast/common/synthetic_scene.hpp"
#include "roomcast/headpose/acquisition.hpp"
#include "roomcast/headpose/head_tracker.hpp"

using namespace roomcast;
using namespace roomcast::headpose;

namespace {

// Where the colour trackers' centre lies (what hintPosition() takes): in front of and below
// the head centre, as ModelParams::colour_centre_in_head_m says.
cv::Vec3d colourCentre(const SceneTruth& t) {
  const cv::Vec3d f = cv::normalize(t.facing);
  const cv::Vec3d right = cv::normalize(f.cross(cv::Vec3d(0, 0, 1))), up = right.cross(f);
  const cv::Vec3d& o = ModelParams{}.colour_centre_in_head_m;
  return t.head_centre_m + right * o[0] + f * o[1] + up * o[2];
}

constexpr double kPi = 3.14159265358979323846;

struct Pair {
  explicit Pair(std::uint64_t seed = 3, const char* a = "cam2", const char* b = "cam3")
      : scene(room, seed),
        idx{scene.cameraIndex(a), scene.cameraIndex(b)},
        cams{scene.cameras()[static_cast<std::size_t>(idx[0])],
             scene.cameras()[static_cast<std::size_t>(idx[1])]} {}
  RoomConfig room = loadRoomConfig(std::string(ROOMCAST_SOURCE_DIR) + "/config/classroom.yaml");
  SyntheticScene scene;
  std::vector<int> idx;
  std::vector<CameraModel> cams;

  std::vector<cv::Mat> frames(std::int64_t f) const {
    std::vector<cv::Mat> out(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) scene.render(f, idx[k], out[k]);
    return out;
  }
  std::vector<cv::Mat> blank() const {
    return std::vector<cv::Mat>(2, cv::Mat(cams[0].image_size, CV_8UC3, cv::Scalar(90, 110, 120)));
  }
  bool bothSee(const SceneTruth& t) const {
    return t.cameras[static_cast<std::size_t>(idx[0])].face_visible &&
           t.cameras[static_cast<std::size_t>(idx[1])].face_visible;
  }
  // The first frame from `from` where both cameras see the face.
  std::int64_t bothSee(std::int64_t from) const {
    for (std::int64_t f = from; f < scene.frameCount(); ++f)
      if (bothSee(scene.truth(f))) return f;
    return -1;
  }
  Acquisition acquire(std::int64_t f) const {
    const SceneTruth t = scene.truth(f);
    std::vector<std::vector<cv::Point2d>> pts;
    for (int i : idx) pts.push_back(t.cameras[static_cast<std::size_t>(i)].face_points_px);
    return acquireFromPoints(cams, frames(f), pts);
  }
};

// Manual acquisition at the first frame where both cameras see the face: the frame (-1:
// none) and the acquisition, for a tracker to start from.
struct Start {
  std::int64_t frame = -1;
  Acquisition acq;
};
Start acquireFirst(const Pair& p) {
  Start s;
  s.frame = p.bothSee(0);
  if (s.frame >= 0) s.acq = p.acquire(s.frame);
  return s;
}

double angleDeg(const cv::Vec3d& a, const cv::Vec3d& b) {
  return std::acos(std::clamp(a.dot(b) / (cv::norm(a) * cv::norm(b)), -1.0, 1.0)) * 180 / kPi;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? -1 : v[v.size() / 2];
}

}  // namespace

TEST(HeadFrame, ForwardFollowsTheSyntheticFace) {
  Pair p;
  const SceneTruth t = p.scene.truth(100);
  FeaturePoints pts, model;
  std::copy(t.face_points_m.begin(), t.face_points_m.end(), pts.begin());
  const auto pose = headFrameFromPoints(pts, {}, model);
  ASSERT_TRUE(pose);
  const cv::Vec3d forward(pose->R(0, 1), pose->R(1, 1), pose->R(2, 1));
  EXPECT_LT(angleDeg(forward, t.facing), 4.0);
  EXPECT_LT(cv::norm(pose->t - t.head_centre_m), 0.02);
  // Degenerate: all points the same.
  FeaturePoints same;
  same.fill(cv::Vec3d(1, 1, 1));
  EXPECT_FALSE(headFrameFromPoints(same, {}, model));
  pts[3][0] = std::nan("");
  EXPECT_FALSE(headFrameFromPoints(pts, {}, model));
}

TEST(HeadTracker, TracksTheSyntheticHeadAfterManualAcquisition) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  EXPECT_LT(s.acq.reprojection_rms_px, 0.5);
  HeadPoseTracker tracker(p.cams);
  tracker.setModel(s.acq.model, s.acq.pose);
  std::vector<double> ang, pos;
  int reliable = 0, both = 0;
  for (std::int64_t f = s.frame + 1; f < s.frame + 120; ++f) {
    const HeadPoseResult r = tracker.track(p.frames(f));
    ASSERT_NE(r.status, HeadPoseStatus::kBadInput) << r.error;
    const SceneTruth t = p.scene.truth(f);
    const bool see = p.bothSee(t);
    both += see;
    if (!r.reliable) continue;
    reliable += see;
    ang.push_back(angleDeg(r.forward, t.facing));
    pos.push_back(cv::norm(r.position_m - t.head_centre_m));
    ASSERT_EQ(r.face_angle_deg.size(), 2u);
  }
  std::printf("both see %d, reliable there %d, median angle %.2f deg, position %.3f m\n", both,
              reliable, median(ang), median(pos));
  // 54 of 57 (median angle 4.0 deg) with templates blended at the fitted pose every frame
  // (template_refresh_alpha 0.1), 50 of 57 (3.4 deg) with the default's fixed templates, which
  // hold more frames over the eval's seeds (server/headpose/README.md, (14)).
  EXPECT_GE(reliable, 0.85 * both);
  EXPECT_LT(median(ang), 5.0);
  EXPECT_LT(median(pos), 0.02);
}

// A model whose head frame is off the face (what a monocular acquisition's guessed heading
// and head centre give: the points fit the images, the frame does not) is re-derived from the
// stereo features while tracking; without the refinement the bias stays, or the colour
// trackers' centre rules the biased poses out (max_hint_offset_m). cam1 sees the face
// frontally and cam2 at ~60 degrees there: 4-6 features triangulate.
TEST(HeadTracker, StereoRefinementCorrectsABiasedHeadFrame) {
  const Pair p(1, "cam1", "cam2");
  constexpr std::int64_t kStart = 210, kEnd = 300;
  const Acquisition acq = p.acquire(kStart);
  ASSERT_TRUE(acq.ok) << acq.error;
  // The frame turned 12 degrees about its up axis and moved 2 cm: the same image points.
  constexpr double kBias = 12 * kPi / 180;
  RigidTransform bias;
  bias.R = cv::Matx33d(std::cos(kBias), -std::sin(kBias), 0, std::sin(kBias), std::cos(kBias), 0, 0,
                       0, 1);
  bias.t = {0.02, 0.0, 0.0};
  FacialModel model = acq.model;
  for (int i = 0; i < kFeatureCount; ++i) {
    model.points_m[i] = bias.R.t() * (acq.model.points_m[i] - bias.t);
    model.normals[i] = bias.R.t() * acq.model.normals[i];
  }
  RigidTransform start;
  start.R = acq.pose.R * bias.R;
  start.t = acq.pose.R * bias.t + acq.pose.t;
  // The median angle error of the reliable frames: after the first refinement (refined), or
  // after the first 45 frames (unrefined); -1 when there is none.
  auto run = [&](bool refine, int& refinements, double& position) {
    TrackerParams params;
    params.refine_model_from_stereo = refine;
    HeadPoseTracker tracker(p.cams, params);
    tracker.setModel(model, start);
    std::vector<double> ang, pos;
    for (std::int64_t f = kStart + 1; f < kEnd; ++f) {
      const SceneTruth t = p.scene.truth(f);
      // As the colour trackers give it: their centre, a little off.
      tracker.hintPosition(colourCentre(t) + cv::Vec3d(0.01, -0.01, 0.005));
      const HeadPoseResult r = tracker.track(p.frames(f));
      if (!r.reliable || (refine ? tracker.refinements() == 0 : f < kStart + 45)) continue;
      ang.push_back(angleDeg(r.forward, t.facing));
      pos.push_back(cv::norm(r.position_m - t.head_centre_m));
    }
    refinements = tracker.refinements();
    position = median(pos);
    return median(ang);
  };
  int refined = 0, unrefined = 0;
  double pos_refined = 0, pos_unrefined = 0;
  const double with = run(true, refined, pos_refined);
  const double without = run(false, unrefined, pos_unrefined);
  std::printf(
      "biased frame: median angle %.1f deg, position %.3f m after the refinement (%d "
      "refinements); unrefined, after 45 frames: %.1f deg, %.3f m (-1: never reliable)\n",
      with, pos_refined, refined, without, pos_unrefined);
  EXPECT_EQ(unrefined, 0);
  EXPECT_GE(refined, 1);
  EXPECT_GE(with, 0.0);  // -1: no reliable frame
  EXPECT_LT(with, 7.0);  // the bias is 12 degrees
  // Fixed templates hold the biased model too: refined 6.1, unrefined 8.7 deg (templates
  // blended every frame: 3.7, never reliable unrefined).
  if (without >= 0) {
    EXPECT_LT(with, without);
  }
}

// max_hint_offset_m: a pose the colour trackers' head centre contradicts is not reliable.
TEST(HeadTracker, APoseFarFromTheHintIsNotReliable) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  TrackerParams params;
  params.max_hint_offset_m = {0.05, 0.05, 0.05};
  HeadPoseTracker tracker(p.cams, params);
  tracker.setModel(s.acq.model, s.acq.pose);
  int agreeing = 0, contradicted = 0;
  for (std::int64_t f = s.frame + 1; f < s.frame + 41; ++f) {
    const bool far = f > s.frame + 30;
    const cv::Vec3d off = far ? cv::Vec3d(0.15, 0, 0) : cv::Vec3d(0.01, -0.01, 0.005);
    ASSERT_TRUE(tracker.hintPosition(colourCentre(p.scene.truth(f)) + off));
    const HeadPoseResult r = tracker.track(p.frames(f));
    (far ? contradicted : agreeing) += r.reliable;
  }
  std::printf("reliable: %d of 30 frames with the hint near, %d of 10 with it 15 cm off\n",
              agreeing, contradicted);
  EXPECT_GE(agreeing, 20);
  EXPECT_EQ(contradicted, 0);
}

// What each view allows, and the order of the front rho, on a head at the origin facing +y.
TEST(HeadTracker, ViewHintsBoundTheFaceAngles) {
  Pair p;
  HeadPoseTracker tracker(p.cams);
  RigidTransform pose;  // identity: right x, forward y, up z
  const cv::Vec3d ahead(0, 3, 0), beside(3, 0, 0), behind(0, -3, 0);
  auto agrees = [&](const std::vector<ViewHint>& hints) {
    EXPECT_EQ(tracker.hintViews(hints), static_cast<int>(hints.size()));
    return tracker.agreesWithViews(pose);
  };
  EXPECT_TRUE(agrees({}));
  EXPECT_TRUE(agrees({{ahead, "front"}, {beside, "side"}, {behind, "back"}}));
  EXPECT_FALSE(agrees({{ahead, "back"}}));
  EXPECT_FALSE(agrees({{behind, "front"}}));
  EXPECT_FALSE(agrees({{ahead, "side"}}));
  EXPECT_TRUE(agrees({{beside, "front"}}));  // 90 degrees is still a front view (<= 100)
  // The higher front rho must be the more frontal camera (beyond the margin and tolerance).
  EXPECT_TRUE(agrees({{ahead, "front", 0.9}, {beside, "front", 0.5}}));
  EXPECT_FALSE(agrees({{ahead, "front", 0.5}, {beside, "front", 0.9}}));
  EXPECT_TRUE(agrees({{ahead, "front", 0.5}, {beside, "front", 0.52}}));  // within the margin
  EXPECT_TRUE(agrees({{ahead, "front"}, {beside, "front", 0.9}}));        // unknown rho
}

// The colour trackers' views: a camera that sees the back of the head rules out a pose whose
// face looks at it, and one that sees the face a pose that turns the back to it.
TEST(HeadTracker, APoseTheViewsContradictIsNotReliable) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  HeadPoseTracker tracker(p.cams);
  tracker.setModel(s.acq.model, s.acq.pose);
  int agreeing = 0, contradicted = 0;
  for (std::int64_t f = s.frame + 1; f < s.frame + 41; ++f) {
    const SceneTruth t = p.scene.truth(f);
    std::vector<ViewHint> views;
    for (std::size_t k = 0; k < p.idx.size(); ++k) {
      const double a = t.cameras[static_cast<std::size_t>(p.idx[k])].face_angle_deg;
      views.push_back({p.cams[k].centre(), a < 60 ? "front" : a < 120 ? "side" : "back"});
    }
    // A third camera, 3 m in front of the face or behind the head, that says the opposite.
    const bool wrong = f > s.frame + 30;
    if (wrong && f % 2)
      views.push_back({t.head_centre_m + 3.0 * t.facing, "back"});
    else if (wrong)
      views.push_back({t.head_centre_m - 3.0 * t.facing, "front"});
    ASSERT_EQ(tracker.hintViews(views), static_cast<int>(views.size()));
    const HeadPoseResult r = tracker.track(p.frames(f));
    (wrong ? contradicted : agreeing) += r.reliable;
  }
  std::printf("reliable: %d of 30 frames with true views, %d of 10 with a contradicting one\n",
              agreeing, contradicted);
  EXPECT_GE(agreeing, 20);
  EXPECT_EQ(contradicted, 0);
  // Unknown views and non-finite centres say nothing.
  EXPECT_EQ(tracker.hintViews({{p.cams[0].centre(), "top"},
                               {{std::nan(""), 0, 0}, "front"},
                               {p.cams[1].centre(), "side"}}),
            1);
}

TEST(HeadTracker, BadInputIsAResultAndLeavesTheStateAlone) {
  Pair p;
  HeadPoseTracker tracker(p.cams);
  auto frames = p.frames(0);
  EXPECT_EQ(tracker.track(frames).status, HeadPoseStatus::kNoModel);
  EXPECT_EQ(tracker.track({frames[0]}).status, HeadPoseStatus::kBadInput);
  auto empty = frames;
  empty[1] = cv::Mat();
  const HeadPoseResult r = tracker.track(empty);
  EXPECT_EQ(r.status, HeadPoseStatus::kBadInput);
  EXPECT_NE(r.error.find("cam3"), std::string::npos) << r.error;
  auto small = frames;
  small[0] = cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(0));
  EXPECT_NE(tracker.track(small).error.find("160x120"), std::string::npos);
  auto wrong = frames;
  wrong[0] = cv::Mat(frames[0].size(), CV_32FC1, cv::Scalar::all(0));
  EXPECT_EQ(tracker.track(wrong).status, HeadPoseStatus::kBadInput);
  EXPECT_FALSE(tracker.hintPosition({std::nan(""), 0, 0}));
}

TEST(HeadTracker, LosesTheFaceOnBlankFramesAndRecovers) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  const std::int64_t f0 = s.frame;
  HeadPoseTracker tracker(p.cams);
  tracker.setModel(s.acq.model, s.acq.pose);
  for (std::int64_t f = f0 + 1; f < f0 + 10; ++f) tracker.track(p.frames(f));
  for (int k = 0; k < 5; ++k) {
    const HeadPoseResult r = tracker.track(p.blank());
    EXPECT_EQ(r.status, HeadPoseStatus::kLost);
    EXPECT_FALSE(r.reliable);
  }
  EXPECT_TRUE(tracker.lost());
  bool resumed = false;
  for (std::int64_t f = f0 + 15; f < f0 + 30 && !resumed; ++f)
    resumed = tracker.track(p.frames(f)).recovered;
  EXPECT_TRUE(resumed);
  EXPECT_GE(tracker.recoveries(), 1);
}

TEST(HeadTracker, ProbeMeasuresAtAGivenPoseAndLeavesTheStateAlone) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  HeadPoseTracker tracker(p.cams);
  tracker.setModel(s.acq.model, s.acq.pose);
  EXPECT_EQ(tracker.probe(s.acq.pose, 6).status, HeadPoseStatus::kNoModel);  // no frames yet
  const HeadPoseResult r = tracker.track(p.frames(s.frame + 1));
  ASSERT_TRUE(r.reliable);
  // Where the tracker fitted: the features measure again; the head turned 90 degrees: not.
  EXPECT_TRUE(tracker.probe(r.pose, 6).reliable);
  RigidTransform turned = r.pose;
  turned.R = uprightPose(r.yaw_deg + 90, r.pitch_deg, r.pose.t).R;
  EXPECT_FALSE(tracker.probe(turned, 6).reliable);
  // The state is the tracker's: the next frame tracks on from its own pose.
  EXPECT_TRUE(tracker.track(p.frames(s.frame + 2)).reliable);
  EXPECT_EQ(tracker.recoveries(), 0);
}

TEST(Acquisition, ManualModeRejectsBadPoints) {
  Pair p;
  const std::int64_t f0 = p.bothSee(0);
  const SceneTruth t = p.scene.truth(f0);
  std::vector<std::vector<cv::Point2d>> pts;
  for (int i : p.idx) pts.push_back(t.cameras[static_cast<std::size_t>(i)].face_points_px);
  // One view only.
  auto one = pts;
  one[1].clear();
  EXPECT_FALSE(acquireFromPoints(p.cams, p.frames(f0), one).ok);
  // Views that disagree (a feature moved by 20 px in one view).
  auto off = pts;
  off[1][2].x += 20;
  const Acquisition bad = acquireFromPoints(p.cams, p.frames(f0), off);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("right_eye_inner"), std::string::npos) << bad.error;
  // Empty frames.
  EXPECT_FALSE(acquireFromPoints(p.cams, {cv::Mat(), cv::Mat()}, pts).ok);
}

// Beyond the seed: templates cut with the face at ~60 degrees to the camera, searched when the
// face looks at it (the texture twice as wide now): warped to the predicted view they
// correlate better than as cut, and a camera without templates of its own gets usable ones
// from the other camera.
TEST(FacialModel, WarpedTemplatesFollowAFaceThatTurned) {
  Pair p;
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  const Acquisition& acq = s.acq;
  // Later, the face looks at cam2 (6.5-10.5 s of the path).
  const std::int64_t f1 = 8 * 30;
  const SceneTruth t1 = p.scene.truth(f1);
  ASSERT_LT(t1.cameras[static_cast<std::size_t>(p.idx[0])].face_angle_deg, 25);
  FeaturePoints pts, unused;
  std::copy(t1.face_points_m.begin(), t1.face_points_m.end(), pts.begin());
  const auto pose1 = headFrameFromPoints(pts, acq.model.params, unused);
  ASSERT_TRUE(pose1);
  cv::Mat gray = toGray(p.frames(f1)[0]);
  const FeaturePixels px = projectModel(acq.model, *pose1, p.cams[0]);
  auto best = [&](const cv::Mat& T, int i) {
    cv::Mat win, res;
    cv::getRectSubPix(gray, {T.cols + 6, T.rows + 6},
                      cv::Point2f(static_cast<float>(px[i].x), static_cast<float>(px[i].y)), win,
                      CV_32F);
    cv::matchTemplate(win, T, res, cv::TM_CCOEFF_NORMED);
    double m = 0;
    cv::minMaxLoc(res, nullptr, &m);
    return m;
  };
  double as_cut = 0, warped = 0, shared = 0;
  int n = 0;
  for (int i = 0; i < kFeatureCount; ++i) {
    if (!acq.model.hasTemplate(0, i)) continue;
    const auto J = featureJacobian(acq.model, i, *pose1, p.cams[0]);
    ASSERT_TRUE(J);
    const cv::Mat W = warpedTemplate(acq.model, 0, i, *J);
    const cv::Mat S = warpedTemplate(acq.model, 1, i, *J);  // cam3's texture in cam2's view
    if (W.empty() || S.empty()) continue;
    as_cut += best(acq.model.templates[0][static_cast<std::size_t>(i)], i);
    warped += best(W, i);
    shared += best(S, i);
    ++n;
  }
  ASSERT_GE(n, 2);  // measured: 2 of 6 features have both textures within the warp limit
  std::printf("mean correlation over %d features: as cut %.2f, warped %.2f, cam3's warped %.2f\n",
              n, as_cut / n, warped / n, shared / n);
  EXPECT_GT(warped, as_cut);
  EXPECT_GT(shared / n, 0.5);
}

// Beyond the seed: error recovery after the head turned and moved while it was not seen
// (what the classroom's pair lives through: lost in a turn seen by one camera, the face then
// looks between the two cameras). The tracker learns the head's appearance while tracking; a
// recovery renders it at every heading around the hinted centre. Before, recovery searched
// with 7-pixel feature templates at twelve headings around the last orientation, and either
// found nothing or "recovered" at a wrong heading (measured in roomcast-eval headpose: yaw
// errors of 40-115 degrees after recoveries on seed 5).
class RecoveryAfterATurn : public ::testing::TestWithParam<bool> {};

TEST_P(RecoveryAfterATurn, FindsTheRightHeading) {
  Pair p;
  // Track from where the face looks between the pair (at cam1) ...
  const Start s = acquireFirst(p);
  ASSERT_GE(s.frame, 0);
  ASSERT_TRUE(s.acq.ok) << s.acq.error;
  TrackerParams params;
  params.use_appearance = GetParam();
  HeadPoseTracker tracker(p.cams, params);
  tracker.setModel(s.acq.model, s.acq.pose);
  for (std::int64_t f = s.frame + 1; f < s.frame + 45; ++f) {
    tracker.hintPosition(colourCentre(p.scene.truth(f)));
    tracker.track(p.frames(f));
  }
  // ... lose it (blank frames) ...
  for (int k = 0; k < 3; ++k) EXPECT_FALSE(tracker.track(p.blank()).reliable);
  ASSERT_TRUE(tracker.lost());
  // ... and see it again when it looks at cam2 (6.5-10.5 s): some 60 degrees of heading
  // away, more than a metre along the board. The hint is off by 2 cm, as the colour
  // trackers' centres are.
  int recovered_at = -1;
  double angle_error = 180;
  for (std::int64_t f = 8 * 30; f < 8 * 30 + 15 && recovered_at < 0; ++f) {
    const SceneTruth t = p.scene.truth(f);
    tracker.hintPosition(colourCentre(t) + cv::Vec3d(0.015, -0.01, 0.01));
    const HeadPoseResult r = tracker.track(p.frames(f));
    if (!r.reliable) continue;
    recovered_at = static_cast<int>(f);
    angle_error = angleDeg(r.forward, t.facing);
  }
  std::printf("appearance %s: recovered at frame %d, angle error %.1f deg\n",
              GetParam() ? "on" : "off", recovered_at, angle_error);
  if (!GetParam()) {
    // The feature-template search alone (the default, and what ran before): no recovery
    // with the right heading here. Documents the gap; fails when that search gets better.
    EXPECT_FALSE(recovered_at >= 0 && angle_error < 12.0);
    return;
  }
  ASSERT_GE(recovered_at, 0);
  EXPECT_LT(angle_error, 12.0);
}

INSTANTIATE_TEST_SUITE_P(HeadTracker, RecoveryAfterATurn, ::testing::Values(false, true),
                         [](const auto& info) {
                           return info.param ? "Appearance" : "FeaturesOnly";
                         });

// Several target models: every frame reports rho against each, the best view follows the
// head's turn through the smoothed similarities, and adaptation is slow and optional.
#include <gtest/gtest.h>

#include "blob_scene.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

TEST(TargetModels, BestViewFollowsTheTurnWithoutFlippingOnOneFrame) {
  blob::Scene scene;
  auto t = Tracker::create({}, {blob::model("front"), blob::model("back", true)});
  t->initAround({blob::pathAt(0, scene.size)}, 2.0);
  TrackResult r;
  for (int i = 0; i < 15; ++i) r = t->update(scene.frame(i));
  ASSERT_EQ(r.scores.size(), 2u);
  EXPECT_EQ(r.best_view, "front");
  EXPECT_GT(r.scores[0].rho, r.scores[1].rho);
  // One frame from behind: the raw rho flips, the smoothed one (s = 0.7) does not.
  r = t->update(scene.frame(15, true, true));
  EXPECT_GT(r.scores[1].rho, r.scores[0].rho);
  EXPECT_EQ(r.best_view, "front");
  r = t->update(scene.frame(16));
  EXPECT_EQ(r.best_view, "front");
  // Turned away for good: the back model wins within a few frames and tracking goes on.
  int switched = -1;
  for (int i = 17; i < 40; ++i) {
    r = t->update(scene.frame(i, true, true));
    if (r.best_view == "back" && switched < 0) switched = i - 17;
  }
  EXPECT_GE(switched, 1);
  EXPECT_LE(switched, 6);
  EXPECT_EQ(r.status, TrackStatus::Tracking);
  const Ellipse truth = blob::pathAt(39, scene.size);
  EXPECT_LT(std::hypot(r.estimate.x - truth.x, r.estimate.y - truth.y), 6.0);
  EXPECT_NEAR(r.scores[1].rho_smoothed, r.scores[1].rho, 0.1);
}

TEST(TargetModels, AdaptationMovesOnlyNonFrontModelsByDefault) {
  blob::Scene scene;
  Tracker::Params p;
  p.adapt_alpha = 0.1;
  p.adapt_min_rho = 0.5;
  const TargetModel front = blob::model("front"), back = blob::model("back", true);
  auto t = Tracker::create(p, {front, back});
  t->initAround({blob::pathAt(0, scene.size)}, 2.0);
  for (int i = 0; i < 20; ++i) t->update(scene.frame(i));
  EXPECT_EQ(t->models()[0].histogram, front.histogram);  // front is never adapted
  for (int i = 20; i < 40; ++i) t->update(scene.frame(i, true, true));
  const double moved = 1.0 - bhattacharyya(t->models()[1].histogram, back.histogram);
  EXPECT_GT(moved, 1e-5);
  EXPECT_LT(moved, 0.1);  // slowly
  EXPECT_EQ(t->models()[0].histogram, front.histogram);

  p.adapt_front = true;
  auto f = Tracker::create(p, {front, back});
  f->initAround({blob::pathAt(0, scene.size)}, 2.0);
  for (int i = 0; i < 20; ++i) f->update(scene.frame(i));
  EXPECT_NE(f->models()[0].histogram, front.histogram);
  // Off by default.
  auto off = Tracker::create({}, {front, back});
  off->initAround({blob::pathAt(0, scene.size)}, 2.0);
  for (int i = 20; i < 40; ++i) off->update(scene.frame(i, true, true));
  EXPECT_EQ(off->models()[1].histogram, back.histogram);
}

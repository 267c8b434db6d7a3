// A head that leaves the frame (issue 27 item 5), on walk_clip.hpp's clip: a person walking a
// third of his head's width per frame out of the image for two seconds and back, with a static
// look-alike (a chair whose cushion has the face's colour) that the filter goes to while he is
// away. The lock lets go of a box mostly outside the image, what the samples hold while he is
// out is not tracked, and the estimate is on the head again within a few frames of his return.
#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

#include "roomcast/tracking/tracker.hpp"
#include "walk_clip.hpp"

using namespace roomcast::tracking;

namespace {

struct WalkRun {
  int counted = 0, on_head = 0;   // frames the head is at least half visible; IoU > 0.5
  int reacquire = -1;             // frames from his return to tracking him at IoU > 0.5
  int tracking_while_out = 0;     // frames `tracking` while the head is wholly out of view
  int locked_mostly_outside = 0;  // frames locked on a box less than half inside the image
  double success() const { return counted ? static_cast<double>(on_head) / counted : 0.0; }
};

WalkRun track(const walk::Clip& clip) {
  auto t = Tracker::create(Tracker::Params{}, {clip.model()});
  const cv::Mat bg = clip.background();
  cv::RNG rng(clip.seed);
  WalkRun run;
  bool away = false;
  int back = -1;
  for (int i = 0; i < clip.frameCount(); ++i) {
    const cv::Mat frame = clip.frame(i, bg, rng);
    if (i == 0) t->initAround({clip.head(0)}, 1.0);
    const TrackResult r = t->update(frame);
    if (i == 0) continue;
    const double visible = clip.visible(i);
    const bool tracking = r.status == TrackStatus::Tracking;
    const Ellipse e = r.estimate.ellipse();
    if (visible <= 0) {
      away = true;
      run.tracking_while_out += tracking ? 1 : 0;
    } else if (away && visible >= 0.5) {
      away = false;
      back = i;
    }
    const cv::Rect2d box(e.x - e.hx, e.y - e.hy, 2 * e.hx, 2 * e.hy);
    if (r.correlation_locked &&
        (box & cv::Rect2d(0, 0, frame.cols, frame.rows)).area() < 0.5 * box.area())
      ++run.locked_mostly_outside;
    if (visible < 0.5) continue;
    ++run.counted;
    const bool on = blob::iou(e, clip.head(i)) > 0.5;
    run.on_head += on ? 1 : 0;
    if (back >= 0 && run.reacquire < 0 && tracking && on) run.reacquire = i - back;
  }
  return run;
}

std::string name(const walk::Clip& c) {
  std::ostringstream s;
  s << (c.kind == walk::Kind::Leave ? "leave" : "occlusion") << " at " << c.speed_widths
    << " widths/frame, seed " << c.seed;
  return s.str();
}

}  // namespace

// Before (today's main on the same clips): 29 of the ~60 frames out `tracking` the chair (the
// evidence timeout), the lock held on a box 52 % outside; docs/notes/tracking.md.
TEST(Walking, AHeadThatLeavesTheImageIsLetGoAndReacquiredWhenItComesBack) {
  for (int seed = 1; seed <= 3; ++seed) {
    walk::Clip clip;
    clip.kind = walk::Kind::Leave;
    clip.speed_widths = 0.3;
    clip.chair_like_face = true;
    clip.seed = seed;
    const WalkRun run = track(clip);
    std::printf("%s: success %.3f, reacquire %d frames, tracking while out %d frames\n",
                name(clip).c_str(), run.success(), run.reacquire, run.tracking_while_out);
    EXPECT_EQ(run.locked_mostly_outside, 0) << name(clip);
    // Out for about two seconds: not `tracking` the chair the samples go to meanwhile.
    EXPECT_LE(run.tracking_while_out, 3) << name(clip);
    EXPECT_GE(run.reacquire, 0) << name(clip);
    EXPECT_LE(run.reacquire, 10) << name(clip);  // the goal alone, without hints
    EXPECT_GE(run.success(), 0.95) << name(clip);
  }
}

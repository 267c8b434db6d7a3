// The person detector as a second source of person evidence (PersonDetector, OpenCV's HOG
// people detector): a man standing still from the first frame (which motion against a
// background model cannot see: he is the background) keeps his lock with the detector and
// times out without it; a static chair-like blob has no evidence with or without it. On a real
// frame: vtest.avi from Debian's opencv-doc (a fixed camera over a campus path), skipped when
// the package is not installed. The clip is frame 0 held still with sensor noise, at 10 fps;
// the detector runs on every 5th frame (2 Hz, as the worker), fed to the tracker on the next.
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "blob_scene.hpp"
#include "roomcast/tracking/person_detector.hpp"
#include "roomcast/tracking/target_model.hpp"
#include "roomcast/tracking/tracker.hpp"

using namespace roomcast::tracking;

namespace {

const std::string kClip = "/usr/share/doc/opencv-doc/examples/data/vtest.avi";

// vtest.avi frame 0: the man standing on the left of the path (head measured by hand, box
// 232,190 73x145 from the detector) and a place on the grass for a chair.
const Ellipse kStandingHead{268, 226, 6, 7};
const Ellipse kChairBack{150, 420, 9, 10};

cv::Mat firstFrame() {
  cv::VideoCapture cap(kClip);
  cv::Mat f;
  if (!cap.isOpened() || !cap.read(f)) return {};
  return f;
}

// A dark office chair on the grass: a back, a seat and a leg, the colours of a dark jacket.
void drawChair(cv::Mat& img) {
  const cv::Scalar dark(40, 38, 42);
  cv::ellipse(img, cv::Point(150, 420), cv::Size(9, 10), 0, 0, 360, dark, cv::FILLED);
  cv::rectangle(img, cv::Rect(140, 428, 20, 14), dark, cv::FILLED);
  cv::rectangle(img, cv::Rect(136, 442, 28, 5), dark, cv::FILLED);
  cv::rectangle(img, cv::Rect(148, 447, 4, 12), dark, cv::FILLED);
}

struct StillRun {
  int late_frames = 0;    // frames after warm-up + timeout + 0.3 s
  int late_tracking = 0;  // ... reporting tracking
  int late_evidence = 0;  // ... with detector evidence at E[S]
  double detect_ms = 0;   // mean time of a detector run
  int runs = 0;
};

// Tracks `head` on `still` (plus noise) for 6 s at 10 fps, started around it, with or without
// the detector.
StillRun trackStill(const cv::Mat& still, const Ellipse& head, bool detector) {
  Tracker::Params p;
  p.detector_width_px = 0;  // vtest's people are too small for the whole frame at 320 px
  TargetModel model;
  EXPECT_TRUE(makeTargetModel("front", still, head, p.layout, model));
  auto t = Tracker::create(p, {model});
  EXPECT_TRUE(t->initAround({head}, 1.0));
  PersonDetector det(p);
  cv::RNG rng(11);
  const double fps = 10;
  const double limit = p.evidence_warmup_s + p.evidence_timeout_s + 0.3;
  StillRun run;
  for (int i = 0; i < 60; ++i) {
    cv::Mat img = still.clone();
    blob::addNoise(img, rng, 2.0);
    const double time = i / fps;
    const TrackResult r = t->update(img, time);
    EXPECT_TRUE(r.frame_ok);
    if (time > limit) {
      ++run.late_frames;
      run.late_tracking += r.status == TrackStatus::Tracking ? 1 : 0;
      run.late_evidence += r.detector_evidence > 0 ? 1 : 0;
    }
    if (detector && i % 5 == 0) {
      PersonDetections d = det.detect(img, detectorHeads(r), time);
      run.detect_ms += d.detect_ms;
      ++run.runs;
      t->setDetections(std::move(d));
    }
  }
  if (run.runs > 0) run.detect_ms /= run.runs;
  return run;
}

}  // namespace

TEST(PersonDetector, FindsTheStandingManAndNotTheGrass) {
  const cv::Mat f = firstFrame();
  if (f.empty()) GTEST_SKIP() << kClip << " absent (Debian's opencv-doc)";
  Tracker::Params p;
  p.detector_width_px = 0;  // around the heads only
  PersonDetector det(p);
  const PersonDetections d = det.detect(f, {kStandingHead, kChairBack}, 0.0);
  EXPECT_EQ(d.searched.size(), 2u);
  ASSERT_FALSE(d.found.empty());
  EXPECT_EQ(detectionEvidence(d, kStandingHead), 1.0);
  EXPECT_EQ(detectionEvidence(d, kChairBack), 0.0);
  // A head of the wrong size at the right place is not the detected person's.
  EXPECT_EQ(detectionEvidence(d, {268, 226, 20, 24}), 0.0);
  const Ellipse implied = impliedHead(d.found[0]);
  EXPECT_NEAR(implied.x, kStandingHead.x, 12);
  EXPECT_NEAR(implied.y, kStandingHead.y, 14);
}

TEST(PersonDetector, UnusableInputGivesNoDetections) {
  Tracker::Params p;
  PersonDetector det(p);
  EXPECT_TRUE(det.detect(cv::Mat(), {kStandingHead}, 0).found.empty());
  EXPECT_TRUE(
      det.detect(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), {kStandingHead}, 0).found.empty());
  const double nan = std::nan("");
  EXPECT_TRUE(det.regions({640, 480}, {{nan, 10, 5, 5}, {10, 10, -1, 5}}).empty());
  // A head outside the image searches nothing.
  EXPECT_TRUE(det.regions({640, 480}, {{-500, -500, 6, 7}}).empty());
}

TEST(PersonDetectorTracker, AStillPersonFromFrameZeroKeepsTrackingWithTheDetector) {
  const cv::Mat f = firstFrame();
  if (f.empty()) GTEST_SKIP() << kClip << " absent (Debian's opencv-doc)";
  const StillRun with = trackStill(f, kStandingHead, true);
  const StillRun without = trackStill(f, kStandingHead, false);
  ASSERT_GT(with.late_frames, 30);
  // With the detector: tracking throughout, with evidence at E[S] (the first detections come
  // from frame 0, so every late frame has fresh ones).
  EXPECT_EQ(with.late_tracking, with.late_frames);
  EXPECT_EQ(with.late_evidence, with.late_frames);
  // Without it he is background to the motion cue: the lock times out.
  EXPECT_EQ(without.late_tracking, 0);
  std::cout << "detector run around the heads: " << with.detect_ms << " ms (mean of " << with.runs
            << ")\n";
}

TEST(PersonDetectorTracker, AStaticChairHasNoEvidenceWithTheDetector) {
  cv::Mat f = firstFrame();
  if (f.empty()) GTEST_SKIP() << kClip << " absent (Debian's opencv-doc)";
  drawChair(f);
  const StillRun with = trackStill(f, kChairBack, true);
  ASSERT_GT(with.late_frames, 30);
  EXPECT_EQ(with.late_evidence, 0);
  EXPECT_EQ(with.late_tracking, 0);
}

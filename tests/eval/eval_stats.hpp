#pragma once
// Statistics the evals share: percentiles and medians of samples, box overlap, and the
// lock figures (true and false tracking) every tracking and directing eval reports.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast::eval {

// The p-th percentile (0-100) of `v`: the sample at the nearest rank p/100 (n - 1) of the
// sorted samples; `empty` when there are none.
inline double percentile(std::vector<double> v, double p, double empty = -1) {
  if (v.empty()) return empty;
  std::sort(v.begin(), v.end());
  const auto k =
      static_cast<std::size_t>(std::lround(p / 100.0 * static_cast<double>(v.size() - 1)));
  return v[std::min(k, v.size() - 1)];
}

// The median of `v`: the middle sample, or the mean of the two middle ones; `empty` when
// there are none.
inline double median(std::vector<double> v, double empty = -1) {
  if (v.empty()) return empty;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Intersection over union of two boxes; 0 when both are empty.
template <class T>
double iou(const cv::Rect_<T>& a, const cv::Rect_<T>& b) {
  const double inter = static_cast<double>((a & b).area());
  const double uni = static_cast<double>(a.area()) + static_cast<double>(b.area()) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Whether a tracker's estimate centre (x, y) is on a labelled head ellipse (centre cx, cy,
// half axes hx, hy): inside the ellipse grown by half (normalised distance <= 1.5). A lock
// on the shoulders or the neck is on the target; one on the torso, a chair or the other
// person is not.
inline bool onTarget(double x, double y, double cx, double cy, double hx, double hy) {
  if (!(hx > 0) || !(hy > 0)) return false;
  const double dx = (x - cx) / hx, dy = (y - cy) / hy;
  return dx * dx + dy * dy <= 1.5 * 1.5;
}

// One camera's frame as the lock figures see it.
struct LockFrame {
  bool visible = false;    // the target's head is in the image (labelled or rendered)
  bool tracking = false;   // the camera reported `tracking`
  bool on_target = false;  // its estimate is on the head (onTarget); false when not visible
};

// The lock figures of one camera's frames at `fps`:
// - tracking_on_target: frames tracking on the target / frames the target is visible;
// - false tracking: frames reporting `tracking` while not on the target (visible or not),
//   as a fraction of all frames and in seconds; the longest run of them in seconds.
struct LockFigures {
  std::size_t frames = 0, visible = 0, true_tracking = 0, false_tracking = 0;
  std::size_t longest_false_frames = 0;
  double fps = 0;
  double trackingOnTarget() const {
    return visible ? static_cast<double>(true_tracking) / static_cast<double>(visible) : 0.0;
  }
  double falseFraction() const {
    return frames ? static_cast<double>(false_tracking) / static_cast<double>(frames) : 0.0;
  }
  double falseSeconds() const { return fps > 0 ? static_cast<double>(false_tracking) / fps : 0; }
  double longestFalseSeconds() const {
    return fps > 0 ? static_cast<double>(longest_false_frames) / fps : 0.0;
  }
  // Sums another camera's frames into these (the longest false lock is the longest of both).
  void add(const LockFigures& o) {
    frames += o.frames;
    visible += o.visible;
    true_tracking += o.true_tracking;
    false_tracking += o.false_tracking;
    if (o.fps > 0 && (fps <= 0 || o.longestFalseSeconds() > longestFalseSeconds())) {
      longest_false_frames = o.longest_false_frames;
      fps = o.fps;
    }
  }
};

inline LockFigures lockFigures(const std::vector<LockFrame>& frames, double fps) {
  LockFigures f;
  f.fps = fps;
  std::size_t run = 0;
  for (const LockFrame& fr : frames) {
    ++f.frames;
    if (fr.visible) ++f.visible;
    const bool on = fr.visible && fr.on_target;
    if (fr.tracking && on) ++f.true_tracking;
    if (fr.tracking && !on) {
      ++f.false_tracking;
      f.longest_false_frames = std::max(f.longest_false_frames, ++run);
    } else {
      run = 0;
    }
  }
  return f;
}

}  // namespace roomcast::eval

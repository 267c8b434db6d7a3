#pragma once
// The lecturer's head in room coordinates over time: a constant-velocity Kalman filter per
// axis (position and velocity, white acceleration noise), fed by the 3-D points the
// epipolar coordinator's consensus triangulates from the cameras that agree. It predicts
// where the head is at a capture time, gates new measurements against that prediction
// (continuity), and forgets the head after `timeout_s` without a measurement.
//
// Pure computation on capture times (editor-time microseconds). Not thread-safe: one owner.

#include <cstdint>
#include <optional>

#include <opencv2/core.hpp>

namespace roomcast::editor {

struct HeadTrackParams {
  double accel_sigma_m_s2 = 3.0;  // white acceleration noise of a walking person
  double timeout_s = 2.0;         // no measurement for this long: the track is gone
  double max_speed_m_s = 4.0;     // a faster estimated velocity is clamped (a bad pairing)
  double max_coast_s = 0.5;       // predictions move on by the velocity for at most this long
};

class HeadTrack {
 public:
  explicit HeadTrack(HeadTrackParams params = {}) : params_(params) {}

  // A measurement at `time_us` with per-axis standard deviation `sigma_m`. The first
  // measurement (or the first after the timeout) starts the track there at rest. A
  // measurement older than the newest one is ignored (false).
  bool update(std::int64_t time_us, const cv::Vec3d& point_m, double sigma_m);

  // Whether the track exists at `time_us` (a measurement within timeout_s before it).
  bool alive(std::int64_t time_us) const;
  // Position predicted at `time_us` (the newest state moved on by its velocity, for at most
  // max_coast_s); nullopt when not alive.
  std::optional<cv::Vec3d> predict(std::int64_t time_us) const;
  // Standard deviation of the predicted position per axis (the largest of the three), m.
  double positionSigma(std::int64_t time_us) const;
  cv::Vec3d velocity() const { return {axis_[0].v, axis_[1].v, axis_[2].v}; }
  std::int64_t lastUpdateUs() const { return last_us_; }
  std::uint64_t updates() const { return updates_; }
  void reset() { started_ = false; }

 private:
  struct Axis {
    double p = 0, v = 0;               // state
    double ppp = 0, ppv = 0, pvv = 0;  // covariance
  };
  static void propagate(Axis& a, double dt, double q);

  HeadTrackParams params_;
  Axis axis_[3];
  bool started_ = false;
  std::int64_t last_us_ = 0;
  std::uint64_t updates_ = 0;
};

}  // namespace roomcast::editor

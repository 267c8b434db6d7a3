#pragma once
// SyntheticSource: a textured plane (a real image, or procedural multi-scale noise) seen by a
// camera that moves along a known trajectory, so the motion each frame carries is known:
// circle (constant speed on a circle of radius_px), line (back and forth along x), rotate
// (in-plane rotation back and forth up to rotation_deg, with a slow drift), still. Frames
// get Gaussian sensor noise. Pure rendering; paced to fps when realtime is set.
#include <chrono>
#include <string>

#include <opencv2/core.hpp>

#include "roomcast/handheld/frame_source.hpp"

namespace roomcast::handheld {

struct SyntheticParams {
  std::string trajectory = "circle";
  double speed_px = 4.0;      // along the path, pixels per frame
  double radius_px = 40.0;    // circle radius / line half-length
  double rotation_deg = 0.0;  // amplitude of the rotation (trajectory=rotate, or added)
  double rotation_period_frames = 90.0;
  int width_px = 320;
  int height_px = 240;
  double fps = 30.0;
  long frames = 0;           // 0 = endless
  double noise_sigma = 2.0;  // 8-bit levels
  unsigned seed = 1;
  std::string texture;  // image file; empty = procedural
  bool realtime = true;
};

class SyntheticSource : public FrameSource {
 public:
  SyntheticSource(std::string uri, SyntheticParams params);

  bool open(std::string& error) override;
  bool read(SourceFrame& frame) override;
  void close() override { open_ = false; }
  cv::Size size() const override { return {params_.width_px, params_.height_px}; }
  double fps() const override { return params_.fps; }
  const std::string& uri() const override { return uri_; }

  // The plane's pose at frame i: content translation (pixels) and rotation (radians).
  void pose(long i, cv::Point2d& translation, double& angle) const;
  const SyntheticParams& params() const { return params_; }

 private:
  std::string uri_;
  SyntheticParams params_;
  cv::Mat texture_;
  cv::RNG rng_;
  long index_ = 0;
  bool open_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace roomcast::handheld

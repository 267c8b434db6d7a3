#pragma once
// The synthetic cameras' sensor noise (SensorNoise): a pool of Gaussian noise (sigma in 8-bit
// levels), drawn once from the scene's seed, twice the bytes of the largest image and split
// into its positive and negative parts; each (frame, camera) adds a window of it chosen by a
// hash of the seed, frame and camera, with saturation (OpenCV's SIMD kernels). Same seed, same
// noise, bit for bit. Other per-camera sensor effects belong beside it. Pure computation: the
// pool is immutable after construction, so add() may run on several threads at once.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace roomcast::scene {

class SensorNoise {
 public:
  // sigma <= 0: no noise. max_bytes: bytes of the largest image it will be added to.
  SensorNoise(std::uint64_t seed, double sigma, std::size_t max_bytes);

  // Adds the noise of (frame, camera) to `image` (CV_8UC3 of at most max_bytes).
  void add(std::int64_t frame, int camera, cv::Mat& image) const;

 private:
  std::uint64_t seed_;
  double sigma_;
  std::vector<std::uint8_t> up_, down_;
};

}  // namespace roomcast::scene

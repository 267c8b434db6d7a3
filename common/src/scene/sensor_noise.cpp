#include "scene/sensor_noise.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "scene/noise.hpp"
#include "scene/scene_math.hpp"

namespace roomcast::scene {

SensorNoise::SensorNoise(std::uint64_t seed, double sigma, std::size_t max_bytes)
    : seed_(seed), sigma_(sigma), up_(2 * max_bytes), down_(2 * max_bytes) {
  std::mt19937_64 rng(mix64(seed ^ 0x6e6f697365ULL));
  auto store = [&](std::size_t i, double value) {
    const long n = std::clamp(std::lround(value), -255L, 255L);
    up_[i] = static_cast<std::uint8_t>(std::max(0L, n));
    down_[i] = static_cast<std::uint8_t>(std::max(0L, -n));
  };
  for (std::size_t i = 0; i < up_.size(); i += 2) {
    // Box-Muller from the raw 64-bit stream (bit-exact everywhere, unlike
    // std::normal_distribution).
    const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * (1.0 / 9007199254740993.0);
    const double u2 = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
    const double r = sigma * std::sqrt(-2.0 * std::log(u1));
    store(i, r * std::cos(2 * kPi * u2));
    if (i + 1 < up_.size()) store(i + 1, r * std::sin(2 * kPi * u2));
  }
}

void SensorNoise::add(std::int64_t frame, int camera, cv::Mat& image) const {
  if (sigma_ <= 0) return;
  const std::size_t bytes = image.total() * 3;
  std::seed_seq seq{static_cast<std::uint32_t>(seed_), static_cast<std::uint32_t>(seed_ >> 32),
                    static_cast<std::uint32_t>(frame), static_cast<std::uint32_t>(frame >> 32),
                    static_cast<std::uint32_t>(camera)};
  std::mt19937_64 rng(seq);
  // A random window into the pool: saturating add of the positive part, subtract of the
  // negative part.
  const std::size_t offset = static_cast<std::size_t>(rng() % (up_.size() - bytes + 1));
  const cv::Mat up(image.rows, image.cols, CV_8UC3, const_cast<std::uint8_t*>(up_.data() + offset));
  const cv::Mat down(image.rows, image.cols, CV_8UC3,
                     const_cast<std::uint8_t*>(down_.data() + offset));
  cv::add(image, up, image);
  cv::subtract(image, down, image);
}

}  // namespace roomcast::scene

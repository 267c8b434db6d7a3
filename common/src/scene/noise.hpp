#pragma once
// Deterministic hashing and procedural noise of the synthetic classroom: the splitmix64
// finaliser, a hash of integer lattice points to [0, 1), smooth value noise and a
// three-octave fractal sum of it, from which the room's textures (planks, plaster, chalk)
// are made. Same seed and coordinates, same value, bit for bit, on every machine. Pure
// computation, no state: callable from any thread. Inline, as texturing calls them per pixel.

#include <cmath>
#include <cstdint>

#include "scene/scene_math.hpp"

namespace roomcast::scene {

inline std::uint64_t mix64(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Deterministic hash of integer lattice coordinates to [0, 1).
inline double hash01(std::uint64_t seed, std::int64_t a, std::int64_t b = 0, std::int64_t c = 0) {
  std::uint64_t h = mix64(seed ^ mix64(static_cast<std::uint64_t>(a) * 0x100000001b3ULL ^
                                       mix64(static_cast<std::uint64_t>(b) + 0x51ed27ULL) ^
                                       mix64(static_cast<std::uint64_t>(c) * 31 + 7)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// Smooth value noise in [0, 1) over the plane.
inline double valueNoise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double sx = smoothstep(x - fx), sy = smoothstep(y - fy);
  const double a = hash01(seed, ix, iy), b = hash01(seed, ix + 1, iy);
  const double c = hash01(seed, ix, iy + 1), d = hash01(seed, ix + 1, iy + 1);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

// Three octaves of value noise (seeds seed, seed + 1, seed + 2).
inline double fbm(std::uint64_t seed, double x, double y) {
  return 0.55 * valueNoise(seed, x, y) + 0.3 * valueNoise(seed + 1, 2.1 * x, 2.1 * y) +
         0.15 * valueNoise(seed + 2, 4.3 * x, 4.3 * y);
}

}  // namespace roomcast::scene

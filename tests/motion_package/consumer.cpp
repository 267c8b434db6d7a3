// The motion engine on frames it makes itself: a smooth random texture panned by known
// integer steps. Prints one line per frame (valid, integer vector, SSD, sub-pixel motion) and
// exits 1 when a vector differs from the true step, so run.cmake can compare two builds.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "roomcast/motion/grey_image.hpp"
#include "roomcast/motion/motion_engine.hpp"

namespace rm = roomcast::motion;

namespace {

constexpr int kPlaneW = 640, kPlaneH = 480, kFrameW = 320, kFrameH = 240;

// Box-filtered LCG noise: texture with structure at a few pixels, deterministic everywhere.
std::vector<std::uint8_t> plane() {
  std::vector<int> noise(static_cast<std::size_t>(kPlaneW) * kPlaneH);
  std::uint32_t state = 12345;
  for (int& v : noise) {
    state = state * 1664525u + 1013904223u;
    v = static_cast<int>(state >> 24);
  }
  std::vector<std::uint8_t> out(noise.size());
  for (int y = 0; y < kPlaneH; ++y) {
    for (int x = 0; x < kPlaneW; ++x) {
      int sum = 0, n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (x + dx >= 0 && x + dx < kPlaneW && y + dy >= 0 && y + dy < kPlaneH) {
            sum += noise[static_cast<std::size_t>(y + dy) * kPlaneW + x + dx];
            ++n;
          }
      out[static_cast<std::size_t>(y) * kPlaneW + x] = static_cast<std::uint8_t>(sum / n);
    }
  }
  return out;
}

}  // namespace

int main() {
  const std::vector<std::uint8_t> p = plane();
  const rm::Point steps[] = {{3, -2}, {-5, 4}, {0, 0}, {12, 7}, {-16, 16}, {6, -16}, {9, 1}};
  rm::MotionEngine engine;
  rm::Point at{160, 120};
  auto frame = [&](rm::Point top_left) {
    return rm::GreyImage{p.data() + static_cast<std::ptrdiff_t>(top_left.y) * kPlaneW + top_left.x,
                         kFrameW, kFrameH, kPlaneW};
  };
  engine.step(frame(at));
  int wrong = 0;
  for (int i = 0; i < 40; ++i) {
    const rm::Point d = steps[i % 7];
    at = at - d;  // content moves by d when the crop window moves by -d (stays inside)
    const rm::MotionResult r = engine.step(frame(at));
    std::printf("%d valid %d integer %d %d ssd %u motion %.17g %.17g confidence %.17g\n", i,
                r.valid ? 1 : 0, r.integer.x, r.integer.y, r.ssd, r.dx, r.dy, r.confidence);
    if (!r.valid || !(r.integer == d)) ++wrong;
  }
  std::printf("wrong vectors: %d\n", wrong);
  return wrong == 0 ? 0 : 1;
}

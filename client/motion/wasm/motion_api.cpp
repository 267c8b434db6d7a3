#include "motion_api.h"

#include <algorithm>
#include <cstddef>
#include <new>
#include <vector>

#include "../src/ssd_kernel.hpp"
#include "roomcast/motion/motion_engine.hpp"

namespace rm = roomcast::motion;

// An engine, the caller's frame buffer and the grey copy of an RGBA frame.
struct RcMotion {
  explicit RcMotion(const rm::MotionParams& p) : engine(p) {}
  rm::MotionEngine engine;
  std::vector<std::uint8_t> frame;
  std::vector<std::uint8_t> grey;
  double result[RC_MOTION_RESULT_SIZE] = {};
};

namespace {
// Frames above this many pixels are refused (a 4K frame is 8.3 Mpx; the page sends 320x240).
constexpr long long kMaxPixels = 4096LL * 4096LL;

bool goodSize(int width, int height, int stride, int channels) {
  return width > 0 && height > 0 && static_cast<long long>(width) * height <= kMaxPixels &&
         stride >= width * channels;
}

int store(RcMotion* e, const rm::MotionResult& m) {
  double* r = e->result;
  r[RC_MOTION_VALID] = m.valid ? 1.0 : 0.0;
  r[RC_MOTION_DX] = m.dx;
  r[RC_MOTION_DY] = m.dy;
  r[RC_MOTION_DTHETA] = m.dtheta;
  r[RC_MOTION_THETA] = m.theta;
  r[RC_MOTION_LEVEL] = m.rotation_level;
  r[RC_MOTION_CONFIDENCE] = m.confidence;
  r[RC_MOTION_SSD] = m.ssd;
  r[RC_MOTION_IX] = m.integer.x;
  r[RC_MOTION_IY] = m.integer.y;
  r[RC_MOTION_RESELECTED] = m.reselected ? 1.0 : 0.0;
  return m.valid ? 1 : 0;
}
}  // namespace

extern "C" {

RcMotion* rc_motion_create(int mode, int block_px, int search_px, int adaptive_window) {
  rm::MotionParams p;
  p.mode = mode == 1 ? rm::MotionMode::Rotation : rm::MotionMode::Translation;
  if (block_px > 0) p.block_px = block_px;
  if (search_px > 0) p.search_px = search_px;
  p.adaptive_window = adaptive_window != 0;
  return new (std::nothrow) RcMotion(p);
}

void rc_motion_destroy(RcMotion* engine) {
  delete engine;
}

uint8_t* rc_motion_frame(RcMotion* engine, int width, int height, int channels) {
  if (engine == nullptr || (channels != 1 && channels != 4) ||
      !goodSize(width, height, width * channels, channels))
    return nullptr;
  engine->frame.resize(static_cast<std::size_t>(width) * height * channels);
  return engine->frame.data();
}

int rc_motion_step_grey(RcMotion* engine, const uint8_t* data, int width, int height, int stride) {
  if (engine == nullptr) return 0;
  if (data == nullptr || !goodSize(width, height, stride, 1)) {
    engine->engine.reset();
    return store(engine, {});
  }
  return store(engine, engine->engine.step(rm::GreyImage{data, width, height, stride}));
}

int rc_motion_step_rgba(RcMotion* engine, const uint8_t* rgba, int width, int height, int stride) {
  if (engine == nullptr) return 0;
  if (rgba == nullptr || !goodSize(width, height, stride, 4)) {
    engine->engine.reset();
    return store(engine, {});
  }
  engine->grey.resize(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* s = rgba + static_cast<std::ptrdiff_t>(y) * stride;
    std::uint8_t* d = engine->grey.data() + static_cast<std::ptrdiff_t>(y) * width;
    for (int x = 0; x < width; ++x, s += 4)
      d[x] = static_cast<std::uint8_t>((77 * s[0] + 150 * s[1] + 29 * s[2] + 128) >> 8);
  }
  return store(engine,
               engine->engine.step(rm::GreyImage{engine->grey.data(), width, height, width}));
}

const double* rc_motion_result(const RcMotion* engine) {
  return engine == nullptr ? nullptr : engine->result;
}

void rc_motion_reset(RcMotion* engine) {
  if (engine != nullptr) engine->engine.reset();
}

const char* rc_motion_simd(void) {
#if defined(ROOMCAST_MOTION_SIMD)
  return ROOMCAST_MOTION_SIMD;
#else
  return "scalar";
#endif
}

}  // extern "C"

#pragma once
// The motion engine behind a C interface, for the phone page: the same functions are compiled
// to WebAssembly (motion_api.cpp with emcc, client/motion/CMakeLists.txt) and called from the
// page's Web Worker, and compiled natively for the test that compares both builds vector for
// vector (tests/wasm). Plain types only, so JavaScript calls them through the module's
// exported functions and reads the result from the module's memory.
//
// Lifecycle: rc_motion_create() -> rc_motion_frame() once per frame size, fill the buffer,
// rc_motion_step_*() once per frame -> rc_motion_result() -> rc_motion_destroy(). An engine
// is not thread-safe (the page keeps one in its worker).
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct RcMotion RcMotion;

// Indices of the doubles rc_motion_result() points at.
enum {
  RC_MOTION_VALID = 0,  // 1 when the vector is valid (not the first frame, not lost)
  RC_MOTION_DX,         // image motion since the previous frame, pixels
  RC_MOTION_DY,
  RC_MOTION_DTHETA,  // rotation since the previous frame, radians (rotation mode)
  RC_MOTION_THETA,   // accumulated rotation, radians
  RC_MOTION_LEVEL,   // quantised accumulated rotation
  RC_MOTION_CONFIDENCE,
  RC_MOTION_SSD,  // best SSD of the first block
  RC_MOTION_IX,   // integer vector of the first block
  RC_MOTION_IY,
  RC_MOTION_RESELECTED,  // 1 when the blocks were (re)selected on this frame
  RC_MOTION_RESULT_SIZE
};

// mode 0 = translation, 1 = rotation; block_px, search_px and adaptive_window as in
// MotionParams (0 or less keeps the default). Null when out of memory.
RcMotion* rc_motion_create(int mode, int block_px, int search_px, int adaptive_window);
void rc_motion_destroy(RcMotion* engine);
// A buffer of width * height * channels bytes that the engine owns (reused while the size
// stays), for the caller to fill with a frame; null for a bad size.
uint8_t* rc_motion_frame(RcMotion* engine, int width, int height, int channels);
// One grey frame (row y at data + y * stride). Returns 1 when the vector is valid.
int rc_motion_step_grey(RcMotion* engine, const uint8_t* data, int width, int height, int stride);
// One RGBA frame (a canvas' ImageData), turned grey with Y = (77 R + 150 G + 29 B + 128) >> 8
// into the engine's own buffer first. Returns 1 when the vector is valid.
int rc_motion_step_rgba(RcMotion* engine, const uint8_t* rgba, int width, int height, int stride);
// The last step's result (RC_MOTION_RESULT_SIZE doubles), valid until the next step.
const double* rc_motion_result(const RcMotion* engine);
// Forgets the tracked blocks (after a pause: the next frame selects new ones).
void rc_motion_reset(RcMotion* engine);
// The SIMD instruction set the engine was built with ("sse2", "wasm-simd128", "scalar").
const char* rc_motion_simd(void);

#ifdef __cplusplus
}
#endif

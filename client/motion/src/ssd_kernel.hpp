#pragma once
// The block matcher's innermost loop: the SSD of 16 pixels, sum (t - c)^2 as an exact
// integer. One 128-bit path per instruction set the engine is built for: SSE2 (every
// x86-64), WebAssembly SIMD (emscripten's -msimd128, the phone page) and NEON (ARM), and
// the scalar loop everywhere else. Each path computes |t - c| in 8 bits, widens it to 16
// bits and sums the squares in 32 bits (at most 16 * 255^2), so all of them return the same
// integer as ssd16Scalar(); tests/unit/motion/test_ssd_kernel.cpp checks that. Defining
// ROOMCAST_MOTION_NO_SIMD forces the scalar loop (tests/motion_package builds the engine so).
#include <cstdint>

#if defined(ROOMCAST_MOTION_NO_SIMD)
#elif defined(__SSE2__)
#include <emmintrin.h>
#define ROOMCAST_MOTION_SIMD "sse2"
#elif defined(__wasm_simd128__)
#include <wasm_simd128.h>
#define ROOMCAST_MOTION_SIMD "wasm-simd128"
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#define ROOMCAST_MOTION_SIMD "neon"
#endif

namespace roomcast::motion::detail {

inline std::int32_t ssd16Scalar(const std::uint8_t* t, const std::uint8_t* c) {
  std::int32_t sum = 0;
  for (int x = 0; x < 16; ++x) {
    const std::int32_t e = std::int32_t{t[x]} - std::int32_t{c[x]};
    sum += e * e;
  }
  return sum;
}

// Unaligned loads of 16 bytes at t and c.
inline std::int32_t ssd16(const std::uint8_t* t, const std::uint8_t* c) {
#if defined(ROOMCAST_MOTION_NO_SIMD)
  return ssd16Scalar(t, c);
#elif defined(__SSE2__)
  const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t));
  const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c));
  const __m128i d = _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a));
  const __m128i zero = _mm_setzero_si128();
  const __m128i lo = _mm_unpacklo_epi8(d, zero), hi = _mm_unpackhi_epi8(d, zero);
  __m128i s = _mm_add_epi32(_mm_madd_epi16(lo, lo), _mm_madd_epi16(hi, hi));
  s = _mm_add_epi32(s, _mm_srli_si128(s, 8));
  s = _mm_add_epi32(s, _mm_srli_si128(s, 4));
  return _mm_cvtsi128_si32(s);
#elif defined(__wasm_simd128__)
  const v128_t a = wasm_v128_load(t), b = wasm_v128_load(c);
  const v128_t d = wasm_v128_or(wasm_u8x16_sub_sat(a, b), wasm_u8x16_sub_sat(b, a));
  const v128_t lo = wasm_u16x8_extend_low_u8x16(d), hi = wasm_u16x8_extend_high_u8x16(d);
  const v128_t s = wasm_i32x4_add(wasm_i32x4_dot_i16x8(lo, lo), wasm_i32x4_dot_i16x8(hi, hi));
  return wasm_i32x4_extract_lane(s, 0) + wasm_i32x4_extract_lane(s, 1) +
         wasm_i32x4_extract_lane(s, 2) + wasm_i32x4_extract_lane(s, 3);
#elif defined(__ARM_NEON)
  const uint8x16_t d = vabdq_u8(vld1q_u8(t), vld1q_u8(c));
  const uint16x8_t lo = vmull_u8(vget_low_u8(d), vget_low_u8(d));
  const uint16x8_t hi = vmull_u8(vget_high_u8(d), vget_high_u8(d));
  const uint64x2_t s = vpaddlq_u32(vaddq_u32(vpaddlq_u16(lo), vpaddlq_u16(hi)));
  return static_cast<std::int32_t>(vgetq_lane_u64(s, 0) + vgetq_lane_u64(s, 1));
#else
  return ssd16Scalar(t, c);  // no SIMD instruction set known here
#endif
}

// SSD of one row of a block: with a compile-time width kB >= 16 the first 16 pixels go
// through ssd16(), the rest (and every pixel when kB == 0, the run-time width b) one by one.
template <int kB>
inline std::int32_t rowSsd(const std::uint8_t* t, const std::uint8_t* c, int b) {
  int x = 0;
  std::int32_t sum = 0;
  if constexpr (kB >= 16) {
    sum = ssd16(t, c);
    x = 16;
  }
  for (; x < (kB > 0 ? kB : b); ++x) {
    const std::int32_t e = std::int32_t{t[x]} - std::int32_t{c[x]};
    sum += e * e;
  }
  return sum;
}

}  // namespace roomcast::motion::detail

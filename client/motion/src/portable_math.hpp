#pragma once
// atan2 computed the same way on every build of the engine. The C libraries differ in the
// last bit (glibc natively, musl in emscripten's WebAssembly), and the phone page must give
// the native engine's vectors bit for bit (tests/wasm), so the engine carries its own: a port
// of FreeBSD msun's s_atan.c and e_atan2.c (as musl has them) that uses only +, -, * and /,
// which IEEE 754 rounds the same everywhere as long as nothing is fused
// (client/motion/CMakeLists.txt builds the engine with -ffp-contract=off).
//
// ====================================================
// Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//
// Developed at SunPro, a Sun Microsystems, Inc. business.
// Permission to use, copy, modify, and distribute this
// software is freely granted, provided that this notice
// is preserved.
// ====================================================
#include <cmath>
#include <cstdint>
#include <cstring>

namespace roomcast::motion::detail {

// The bits of a double (std::bit_cast is missing from emscripten 3.1.6's libc++).
inline std::uint64_t doubleBits(double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

inline double atanPortable(double x) {
  static constexpr double atanhi[] = {
      4.63647609000806093515e-01,  // atan(0.5)hi 0x3FDDAC67, 0x0561BB4F
      7.85398163397448278999e-01,  // atan(1.0)hi 0x3FE921FB, 0x54442D18
      9.82793723247329054082e-01,  // atan(1.5)hi 0x3FEF730B, 0xD281F69B
      1.57079632679489655800e+00,  // atan(inf)hi 0x3FF921FB, 0x54442D18
  };
  static constexpr double atanlo[] = {
      2.26987774529616870924e-17,  // atan(0.5)lo 0x3C7A2B7F, 0x222F65E2
      3.06161699786838301793e-17,  // atan(1.0)lo 0x3C81A626, 0x33145C07
      1.39033110312309984516e-17,  // atan(1.5)lo 0x3C700788, 0x7AF0CBBD
      6.12323399573676603587e-17,  // atan(inf)lo 0x3C91A626, 0x33145C07
  };
  static constexpr double aT[] = {
      3.33333333333329318027e-01,  -1.99999999998764832476e-01, 1.42857142725034663711e-01,
      -1.11111104054623557880e-01, 9.09088713343650656196e-02,  -7.69187620504482999495e-02,
      6.66107313738753120669e-02,  -5.83357013379057348645e-02, 4.97687799461593236017e-02,
      -3.65315727442169155270e-02, 1.62858201153657823623e-02,
  };
  const std::uint32_t hi = static_cast<std::uint32_t>(doubleBits(x) >> 32);
  const bool negative = (hi >> 31) != 0;
  const std::uint32_t ix = hi & 0x7fffffffu;
  int id = 0;
  if (ix >= 0x44100000u) {  // |x| >= 2^66
    if (std::isnan(x)) return x;
    const double z = atanhi[3] + 0x1p-120;
    return negative ? -z : z;
  }
  if (ix < 0x3fdc0000u) {            // |x| < 0.4375
    if (ix < 0x3e400000u) return x;  // |x| < 2^-27
    id = -1;
  } else {
    x = std::fabs(x);
    if (ix < 0x3ff30000u) {    // |x| < 1.1875
      if (ix < 0x3fe60000u) {  // 7/16 <= |x| < 11/16
        id = 0;
        x = (2.0 * x - 1.0) / (2.0 + x);
      } else {  // 11/16 <= |x| < 19/16
        id = 1;
        x = (x - 1.0) / (x + 1.0);
      }
    } else if (ix < 0x40038000u) {  // |x| < 2.4375
      id = 2;
      x = (x - 1.5) / (1.0 + 1.5 * x);
    } else {  // 2.4375 <= |x| < 2^66
      id = 3;
      x = -1.0 / x;
    }
  }
  const double z = x * x, w = z * z;
  const double s1 =
      z * (aT[0] + w * (aT[2] + w * (aT[4] + w * (aT[6] + w * (aT[8] + w * aT[10])))));
  const double s2 = w * (aT[1] + w * (aT[3] + w * (aT[5] + w * (aT[7] + w * aT[9]))));
  if (id < 0) return x - x * (s1 + s2);
  const double r = atanhi[id] - (x * (s1 + s2) - atanlo[id] - x);
  return negative ? -r : r;
}

inline double atan2Portable(double y, double x) {
  constexpr double pi = 3.1415926535897931160E+00;     // 0x400921FB, 0x54442D18
  constexpr double pi_lo = 1.2246467991473531772E-16;  // 0x3CA1A626, 0x33145C07
  if (std::isnan(x) || std::isnan(y)) return x + y;
  const std::uint64_t bx = doubleBits(x), by = doubleBits(y);
  std::uint32_t ix = static_cast<std::uint32_t>(bx >> 32),
                iy = static_cast<std::uint32_t>(by >> 32);
  const std::uint32_t lx = static_cast<std::uint32_t>(bx), ly = static_cast<std::uint32_t>(by);
  if (((ix - 0x3ff00000u) | lx) == 0) return atanPortable(y);     // x = 1.0
  const std::uint32_t m = ((iy >> 31) & 1u) | ((ix >> 30) & 2u);  // 2 * sign(x) + sign(y)
  ix &= 0x7fffffffu;
  iy &= 0x7fffffffu;
  if ((iy | ly) == 0) {  // y = 0
    switch (m) {
      case 0:
      case 1:
        return y;
      case 2:
        return pi;
      default:
        return -pi;
    }
  }
  if ((ix | lx) == 0) return (m & 1u) ? -pi / 2 : pi / 2;  // x = 0
  if (ix == 0x7ff00000u) {                                 // x infinite
    if (iy == 0x7ff00000u) {
      switch (m) {
        case 0:
          return pi / 4;
        case 1:
          return -pi / 4;
        case 2:
          return 3 * pi / 4;
        default:
          return -3 * pi / 4;
      }
    }
    switch (m) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return pi;
      default:
        return -pi;
    }
  }
  if (ix + (64u << 20) < iy || iy == 0x7ff00000u) return (m & 1u) ? -pi / 2 : pi / 2;
  const double z = ((m & 2u) && iy + (64u << 20) < ix) ? 0.0 : atanPortable(std::fabs(y / x));
  switch (m) {
    case 0:
      return z;
    case 1:
      return -z;
    case 2:
      return pi - (z - pi_lo);
    default:
      return (z - pi_lo) - pi;
  }
}

}  // namespace roomcast::motion::detail

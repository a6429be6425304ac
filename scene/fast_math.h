#pragma once
// Branch-free polynomial atan2 and sin/cos for the per-pixel loops of the scene
// renderer. std::atan2/std::sin cost tens of nanoseconds per call and block
// vectorisation; these are plain arithmetic and selects, which the compiler turns into
// SIMD code, and they are accurate to about 2e-7 rad (a few float ulps), far below any
// demosaicing error we measure. The coefficients are minimax-style fits made for this
// project (odd/even polynomials on [0, 1] and [0, pi/2]).
#include <bit>
#include <cmath>
#include <cstdint>

namespace polar::scene::fast {

inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kHalfPi = 1.57079632679490f; // rounds to the float just above pi/2

// atan2(y, x) in [-pi, pi]; atan2(0, 0) = 0. Max error about 2e-7 rad.
// Decisions as 0/1 factors computed from bit patterns. Under GCC's default
// -ftrapping-math a float comparison or a select of computed values ends up as a branch,
// which blocks vectorisation; integer shifts and a multiply-blend do not.
inline std::uint32_t bits(float v) { return std::bit_cast<std::uint32_t>(v); }
// 1.0f if v < 0 (sign bit set, -0 included), else 0.0f.
inline float negative(float v) { return float(bits(v) >> 31); }
// 1.0f if a > b, for non-negative a, b (they order like their bit patterns), else 0.0f.
inline float greater(float a, float b) { return float((bits(b) - bits(a)) >> 31); }

inline float atan2(float y, float x) {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float steep = greater(ay, ax);                 // 1: fold about pi/4
  const float hi = ax + steep * (ay - ax);
  const float lo = ay + steep * (ax - ay);
  const float t = lo / (hi + 1e-30f);                  // in [0, 1]; 0 when x = y = 0
  const float t2 = t * t;
  float p = -0.00405456f;
  p = p * t2 + 0.02186296f;
  p = p * t2 - 0.05591233f;
  p = p * t2 + 0.09642199f;
  p = p * t2 - 0.1390863f;
  p = p * t2 + 0.19946566f;
  p = p * t2 - 0.3332986f;
  p = p * t2 + 0.99999934f;
  const float a = p * t;                               // atan(lo/hi) in [0, pi/4]
  const float b = a + steep * (kHalfPi - 2.0f * a);    // in [0, pi/2]
  const float c = b + negative(x) * (kPi - 2.0f * b);  // in [0, pi]; x = -0 counts as left, like std::atan2
  return std::copysign(c, y);                          // y = -0 gives the negative side, like std::atan2
}

// AoLP from the doubled-angle vector: 0.5*atan2(s, c) folded into [-pi/2, pi/2) in the
// float sense (the float nearest +pi/2 is reported as -pi/2, as the daemon does).
inline float half_angle(float s, float c) {
  const float a = 0.5f * atan2(s, c);
  // Only a = +float(pi/2) needs folding: a >= kHalfPi <=> not (kHalfPi > a) for a >= 0.
  const float top = (1.0f - negative(a)) * (1.0f - greater(kHalfPi, std::fabs(a)));
  return a - top * kPi;
}

// sin and cos of x for |x| <= pi/2. Max error about 1e-7.
inline void sincos_half_turn(float x, float &s, float &c) {
  const float x2 = x * x;
  float ps = -2.3794723e-08f;
  ps = ps * x2 + 2.7518856e-06f;
  ps = ps * x2 - 1.9840703e-04f;
  ps = ps * x2 + 8.3333291e-03f;
  ps = ps * x2 - 1.6666667e-01f;
  ps = ps * x2 + 1.0f;
  s = ps * x;
  float pc = 1.9907926e-09f;
  pc = pc * x2 - 2.7524700e-07f;
  pc = pc * x2 + 2.4801040e-05f;
  pc = pc * x2 - 1.3888885e-03f;
  pc = pc * x2 + 4.1666668e-02f;
  pc = pc * x2 - 0.5f;
  c = pc * x2 + 1.0f;
}

// Folds an angle into [-pi/2, pi/2] modulo pi (an AoLP is an axis, not a direction).
// Only cvttps-style truncation, so it vectorises without SSE4.1 rounding instructions.
inline float fold_half_turn(float a) {
  const float turns = a * (1.0f / kPi);
  const float n = float(int(turns + std::copysign(0.5f, turns)));
  // pi split in two (Cody-Waite): n * 3.140625 is exact, so the subtraction loses nothing.
  return (a - n * 3.140625f) - n * 9.67653589793e-4f;
}

// (cos 2a, sin 2a) for any angle a of moderate size (|a| < 1e6).
inline void cos_sin_double_angle(float a, float &c2, float &s2) {
  float s, c;
  sincos_half_turn(fold_half_turn(a), s, c);
  c2 = c * c - s * s;
  s2 = 2.0f * s * c;
}

// sqrt(x) for x >= 0 without std::sqrt, whose errno handling (for x < 0) is a branch
// that blocks vectorisation: a bit-level first guess of 1/sqrt(x) and three Newton
// steps, relative error about 1e-7; 0 for x = 0.
inline float sqrt_nonnegative(float x) {
  float y = std::bit_cast<float>(0x5f3759dfu - (bits(x) >> 1));
  y = y * (1.5f - 0.5f * x * y * y);
  y = y * (1.5f - 0.5f * x * y * y);
  y = y * (1.5f - 0.5f * x * y * y);
  return x * y;
}

} // namespace polar::scene::fast

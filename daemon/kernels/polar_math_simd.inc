// Branch-free Stokes -> (AoLP, DoLP), written so that the compiler vectorises the loop
// at whatever width the including translation unit's ISA flags allow. Included by
// kernels/{generic,avx2,avx512}/polar_math.cpp *inside* a tier namespace, after
// "kernels/polar_math.h": it includes nothing itself.
//
// Everything here has internal linkage and calls no inline library function (std::min,
// std::fabs, ...): an inline function emitted by the AVX-512 translation unit could
// otherwise be picked by the linker for the generic tier too.
//
// Why no std::sqrt: with the default -fmath-errno GCC keeps a scalar errno path around
// sqrtf and refuses to vectorise the loop. sqrt(S1^2 + S2^2) is computed as
// max * sqrt(1 + (min/max)^2) instead, with a polynomial for sqrt(1 + u), u in [0, 1],
// which is also immune to overflow of S1^2 + S2^2.

namespace {

#if defined(__FMA__)
inline float mul_add(float a, float b, float c) { return __builtin_fmaf(a, b, c); }
#else
inline float mul_add(float a, float b, float c) { return a * b + c; }
#endif

inline float abs_of(float v) { return __builtin_fabsf(v); }
inline float min_of(float a, float b) { return b < a ? b : a; }
inline float max_of(float a, float b) { return a < b ? b : a; }

constexpr float kPi = 3.14159274f;     // float nearest pi
constexpr float kHalfPi = 1.57079637f; // float nearest pi/2

// atan(t) = t * P(t^2) on [0, 1]; near-minimax coefficients fitted for absolute error
// (3.8e-8 in exact arithmetic, ~1.3e-7 evaluated in float).
inline float atan_unit(float t) {
  const float u = t * t;
  float p = -0.00405455846f;
  p = mul_add(p, u, 0.0218629278f);
  p = mul_add(p, u, -0.0559122860f);
  p = mul_add(p, u, 0.0964219421f);
  p = mul_add(p, u, -0.139086291f);
  p = mul_add(p, u, 0.199465647f);
  p = mul_add(p, u, -0.333298594f);
  p = mul_add(p, u, 0.999999344f);
  return p * t;
}

// sqrt(1 + u) on [0, 1]; near-minimax for relative error (2e-8 exact, ~1e-7 in float).
inline float sqrt_one_plus(float u) {
  float p = 0.00144048769f;
  p = mul_add(p, u, -0.00759692723f);
  p = mul_add(p, u, 0.0195673369f);
  p = mul_add(p, u, -0.0361256227f);
  p = mul_add(p, u, 0.0618611276f);
  p = mul_add(p, u, -0.124929875f);
  p = mul_add(p, u, 0.499997050f);
  p = mul_add(p, u, 1.0f);
  return p;
}

} // namespace

void stokes_to_aolp_dolp(const float *__restrict s0, const float *__restrict s1, const float *__restrict s2,
                         float *__restrict aolp, float *__restrict dolp, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const float x = s1[i];
    const float y = s2[i];
    const float ax = abs_of(x);
    const float ay = abs_of(y);
    const float hi = max_of(ax, ay);
    const float lo = min_of(ax, ay);
    // Divide by 1 where hi == 0 (then lo == 0 too): no 0/0, also with denormals-are-zero.
    // Written as an addition: with a plain select GCC folds lo / 1 and turns the select
    // into a branch around the division, which it then cannot vectorise.
    const float t = lo / (hi + (hi > 0.0f ? 0.0f : 1.0f));

    // atan2 by octant: reflect about pi/4, then about pi/2, then take the sign of y.
    // Each reflection is offset + sign * a with both picked by a select of constants: a
    // select between a and an expression of a becomes a branch around the arithmetic
    // (it might trap, says -ftrapping-math), which only AVX-512's masks can vectorise.
    float a = atan_unit(t);
    const bool steep = ay > ax;
    a = mul_add(steep ? -1.0f : 1.0f, a, steep ? kHalfPi : 0.0f);
    const bool left = __builtin_signbit(x) != 0; // x = -0 counts as left, like std::atan2
    a = mul_add(left ? -1.0f : 1.0f, a, left ? kPi : 0.0f);
    // a is in [0, pi] now. Take the sign of y (copysign: y = -0 gives -pi, like
    // std::atan2), except that +pi becomes -pi: AoLP +pi/2 is the orientation -pi/2.
    const float sign_source = a >= kPi ? -1.0f : y;
    aolp[i] = __builtin_copysignf(a, sign_source) * 0.5f;

    // DoLP = (hi / S0) * sqrt(1 + t^2): no intermediate overflows before the clamp.
    const float intensity = s0[i];
    const bool lit = intensity > kMinStokesS0;
    const float ratio = (hi / max_of(intensity, kMinStokesS0)) * sqrt_one_plus(t * t);
    // ratio >= 0, so the clamp to 0 doubles as "no light": a select on the division's
    // result would let the compiler sink the division into a branch and not vectorise.
    dolp[i] = min_of(ratio, lit ? 1.0f : 0.0f);
  }
}

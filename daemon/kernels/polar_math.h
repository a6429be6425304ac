#pragma once
// Array kernels from Stokes parameters to the angle and degree of linear polarization.
//
//   AoLP = 0.5 * atan2(S2, S1), in [-pi/2, pi/2) (+pi/2 is reported as -pi/2)
//   DoLP = sqrt(S1^2 + S2^2) / S0, clamped to [0, 1]; 0 where S0 <= kMinStokesS0
//
// Every finite input, zeros and negatives included, gives a finite result (no NaN).
// The reference tier (std::atan2/std::sqrt in double) is the oracle the tests hold the
// optimized tiers to; each optimized tier is the same branch-free polynomial source
// compiled with that tier's instruction set (kernels/polar_math_simd.inc).
#include <cstddef>
#include <string_view>

#include "core/polar_planes.h"

namespace polar::kernels {

// Below this S0 (normalised units, full scale = 1 per pixel) there is no light to speak
// of and DoLP is reported as 0 rather than as noise divided by almost nothing.
inline constexpr float kMinStokesS0 = 1e-9f;

// The float nearest pi/2 (slightly above it): AoLP values are < kAolpHalfTurn.
inline constexpr float kAolpHalfTurn = 1.57079637f;

// `aolp` and `dolp` receive n values each; they may not alias the inputs.
using StokesToAolpDolpFn = void (*)(const float *s0, const float *s1, const float *s2, float *aolp, float *dolp,
                                    std::size_t n);

struct PolarMathKernels {
  std::string_view tier; // "reference", "generic", "avx2", "avx512"
  StokesToAolpDolpFn stokes_to_aolp_dolp;
};

// The oracle: double-precision std::atan2 / std::sqrt, rounded to float at the end.
const PolarMathKernels &polar_math_reference();
// Per-tier tables; nullptr where the tier was not compiled into this build. A non-null
// table may still need instructions this CPU lacks: kernels/kernel_set.h checks that.
const PolarMathKernels *polar_math_generic();
const PolarMathKernels *polar_math_avx2();
const PolarMathKernels *polar_math_avx512();

// Fills planes.aolp and planes.dolp (resized to planes.s0) from s0, s1, s2 with `math`.
// The second form does rows [y_begin, y_end) only, of planes that all have s0's size
// already, so that a demosaicer can run it on rows still in cache.
void compute_aolp_dolp(const PolarMathKernels &math, PolarPlanes &planes);
void compute_aolp_dolp_rows(const PolarMathKernels &math, PolarPlanes &planes, int y_begin, int y_end);

} // namespace polar::kernels

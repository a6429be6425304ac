// The reference tier of kernels/polar_math.h (the oracle: plain std::atan2/std::sqrt in
// double precision).
#include "kernels/polar_math.h"

#include <algorithm>
#include <cmath>

namespace polar::kernels {
namespace {

void stokes_to_aolp_dolp_reference(const float *s0, const float *s1, const float *s2, float *aolp, float *dolp,
                                   std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const double x = s1[i];
    const double y = s2[i];
    // Round to float first, then fold: a value just below pi/2 may round up to the float
    // nearest pi/2, which names the same orientation as -pi/2.
    const float a = float(0.5 * std::atan2(y, x));
    aolp[i] = a >= kAolpHalfTurn ? -kAolpHalfTurn : a;
    // hypot, not sqrt(x*x + y*y), so that the oracle does not overflow either.
    dolp[i] = s0[i] > kMinStokesS0 ? float(std::min(std::hypot(x, y) / double(s0[i]), 1.0)) : 0.0f;
  }
}

} // namespace

const PolarMathKernels &polar_math_reference() {
  static constexpr PolarMathKernels table{"reference", &stokes_to_aolp_dolp_reference};
  return table;
}

} // namespace polar::kernels

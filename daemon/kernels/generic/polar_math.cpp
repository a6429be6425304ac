// The generic tier of kernels/polar_math.h: the shared branch-free source, compiled with
// the build's baseline flags (SSE2 on x86-64), so it runs on every CPU.
#include <cstddef>

#include "kernels/polar_math.h"

namespace polar::kernels::generic {
#include "kernels/polar_math_simd.inc"
} // namespace polar::kernels::generic

namespace polar::kernels {

const PolarMathKernels *polar_math_generic() {
  static constexpr PolarMathKernels table{"generic", &generic::stokes_to_aolp_dolp};
  return &table;
}

} // namespace polar::kernels

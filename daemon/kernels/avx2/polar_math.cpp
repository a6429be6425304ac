// The avx2 tier of kernels/polar_math.h: the shared branch-free source, compiled with
// -mavx2 -mfma (daemon/CMakeLists.txt).
#include <cstddef>

#include "kernels/polar_math.h"

#if defined(__AVX2__) && defined(__FMA__)
namespace polar::kernels::avx2 {
#include "kernels/polar_math_simd.inc"
} // namespace polar::kernels::avx2
#endif

namespace polar::kernels {

const PolarMathKernels *polar_math_avx2() {
#if defined(__AVX2__) && defined(__FMA__)
  static constexpr PolarMathKernels table{"avx2", &avx2::stokes_to_aolp_dolp};
  return &table;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}

} // namespace polar::kernels

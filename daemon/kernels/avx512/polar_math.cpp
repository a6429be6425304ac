// The avx512 tier of kernels/polar_math.h: the shared branch-free source, compiled with
// -mavx512f -mavx512bw -mavx512dq -mavx512vl -mfma (daemon/CMakeLists.txt).
#include <cstddef>

#include "kernels/polar_math.h"

#if defined(__AVX512F__) && defined(__FMA__)
namespace polar::kernels::avx512 {
#include "kernels/polar_math_simd.inc"
} // namespace polar::kernels::avx512
#endif

namespace polar::kernels {

const PolarMathKernels *polar_math_avx512() {
#if defined(__AVX512F__) && defined(__FMA__)
  static constexpr PolarMathKernels table{"avx512", &avx512::stokes_to_aolp_dolp};
  return &table;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}

} // namespace polar::kernels

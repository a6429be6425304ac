// The avx512 tier of kernels/demosaic_rows.h: the shared loops compiled with this folder's
// ISA flags (daemon/CMakeLists.txt).
#include "kernels/demosaic_rows.h"

#if defined(__AVX512F__) && defined(__FMA__)
namespace polar::kernels::avx512 {
constexpr std::string_view kTierName = "avx512";
#include "kernels/demosaic_rows_simd.inc"
} // namespace polar::kernels::avx512
#endif

namespace polar::kernels {
const DemosaicRowKernels *demosaic_rows_avx512() {
#if defined(__AVX512F__) && defined(__FMA__)
  return &avx512::kDemosaicRows;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}
} // namespace polar::kernels

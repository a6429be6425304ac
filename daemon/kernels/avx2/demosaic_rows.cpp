// The avx2 tier of kernels/demosaic_rows.h: the shared loops compiled with this folder's
// ISA flags (daemon/CMakeLists.txt).
#include "kernels/demosaic_rows.h"

#if defined(__AVX2__) && defined(__FMA__)
namespace polar::kernels::avx2 {
constexpr std::string_view kTierName = "avx2";
#include "kernels/demosaic_rows_simd.inc"
} // namespace polar::kernels::avx2
#endif

namespace polar::kernels {
const DemosaicRowKernels *demosaic_rows_avx2() {
#if defined(__AVX2__) && defined(__FMA__)
  return &avx2::kDemosaicRows;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}
} // namespace polar::kernels

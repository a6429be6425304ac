// The generic tier of kernels/demosaic_rows.h: the shared loops with the build's
// baseline flags (SSE2 on x86-64), so it runs on every CPU.
#include "kernels/demosaic_rows.h"

namespace polar::kernels::generic {
constexpr std::string_view kTierName = "generic";
#include "kernels/demosaic_rows_simd.inc"
} // namespace polar::kernels::generic

namespace polar::kernels {

const DemosaicRowKernels *demosaic_rows_generic() { return &generic::kDemosaicRows; }

} // namespace polar::kernels

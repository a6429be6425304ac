// The generic tier of kernels/demosaic_rows.h: the shared loops with the build's
// baseline flags (SSE2 on x86-64), so it runs on every CPU; and the choice of tier.
#include "kernels/demosaic_rows.h"

namespace polar::kernels::generic {
constexpr std::string_view kTierName = "generic";
#include "kernels/demosaic_rows_simd.inc"
} // namespace polar::kernels::generic

namespace polar::kernels {

const DemosaicRowKernels *demosaic_rows_generic() { return &generic::kDemosaicRows; }

const DemosaicRowKernels *demosaic_rows_for(CpuTier tier) {
  switch (tier) {
  case CpuTier::Generic: return demosaic_rows_generic();
  case CpuTier::Avx2: return demosaic_rows_avx2();
  case CpuTier::Avx512: return demosaic_rows_avx512();
  }
  return nullptr;
}

const DemosaicRowKernels &demosaic_rows_active() {
  static const DemosaicRowKernels &table = []() -> const DemosaicRowKernels & {
    for (int t = static_cast<int>(active_tier()); t > 0; --t)
      if (const DemosaicRowKernels *k = demosaic_rows_for(static_cast<CpuTier>(t)))
        return *k;
    return *demosaic_rows_generic();
  }();
  return table;
}

} // namespace polar::kernels

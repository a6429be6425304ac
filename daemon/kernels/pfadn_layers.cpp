// Choosing the PFADN layer tier (kernels/pfadn_layers.h).
#include "kernels/pfadn_layers.h"

#include "demosaic/pfadn/reference_engine.h"

namespace polar::kernels {


const pfadn::Kernels *pfadn_layers_for(CpuTier tier) {
  switch (tier) {
  case CpuTier::Generic: return pfadn_layers_generic();
  case CpuTier::Avx2: return pfadn_layers_avx2();
  case CpuTier::Avx512: return pfadn_layers_avx512();
  }
  return nullptr;
}

const pfadn::Kernels &pfadn_layers_active() {
  static const pfadn::Kernels &table = []() -> const pfadn::Kernels & {
    // Walk down from the active tier to the best one this build compiled.
    for (int t = static_cast<int>(active_tier()); t >= 0; --t)
      if (const pfadn::Kernels *k = pfadn_layers_for(static_cast<CpuTier>(t)))
        return *k;
    return pfadn::reference_kernels(); // unreachable: the generic tier is always built
  }();
  return table;
}

} // namespace polar::kernels

#include "demosaic/pfadn/kernels.h"

#include "demosaic/pfadn/reference_engine.h"

namespace polar::pfadn {

// The optimised tiers plug in here, chosen by kernels::active_tier() (kernels/cpu_tier.h).
const Kernels &default_kernels() { return reference_kernels(); }

} // namespace polar::pfadn

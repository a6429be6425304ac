#pragma once
// The PFADN layer kernels (demosaic/pfadn/kernels.h) of each SIMD tier: one source,
// kernels/pfadn_layers_simd.inc, compiled per tier with that tier's flags
// (kernels/{generic,avx2,avx512}/pfadn_layers.cpp). Every tier equals the scalar
// reference (demosaic/pfadn/reference_engine.h) within rounding
// (tests/unit/pfadn_layers_test.cpp).
#include "demosaic/pfadn/kernels.h"
#include "kernels/cpu_tier.h"

namespace polar::kernels {

// nullptr where the tier was not compiled; check tier_supported() before running one.
const pfadn::Kernels *pfadn_layers_generic();
const pfadn::Kernels *pfadn_layers_avx2();
const pfadn::Kernels *pfadn_layers_avx512();
const pfadn::Kernels *pfadn_layers_for(CpuTier tier);
// The table for active_tier() (or the best lower tier compiled), chosen once.
const pfadn::Kernels &pfadn_layers_active();

} // namespace polar::kernels

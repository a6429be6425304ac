#pragma once
// The one kernel dispatch object: every kernel family of one SIMD tier, chosen once at
// start-up and passed explicitly to whoever computes (the classical demosaicers, the
// PFADN engine). There is no process-wide "active" table.
//
// select_kernel_set() takes the best tier this CPU supports, lowered (never raised) by
// POLAR_KERNEL_TIER=generic|avx2|avx512; polard logs the choice and override_note once.
// Tests and benches take every tier with kernel_set_for() and compare it to the
// reference kernels (kernels/reference/).
//
// The precision of the PFADN layers (kernels/precision.h) is part of the set: fp32 is
// every tier's own table; bf16 is the avx512 table with the AVX512_BF16 convolutions
// (kernels/pfadn_layers_bf16.h) and needs the avx512 tier, a CPU with AVX512_BF16 and a
// build that compiled those kernels. with_precision() says which of these is missing —
// a set is never silently handed out in another precision than asked.
#include <optional>
#include <string>
#include <string_view>

#include "core/status.h"
#include "kernels/cpu_tier.h"
#include "kernels/demosaic_rows.h"
#include "kernels/pfadn_layers.h"
#include "kernels/polar_math.h"
#include "kernels/precision.h"

namespace polar::kernels {

struct KernelSet {
  CpuTier tier = CpuTier::Generic; // the tier every family below was chosen for
  const PolarMathKernels *polar_math = nullptr;
  const DemosaicRowKernels *demosaic_rows = nullptr;
  const PfadnLayerKernels *pfadn_layers = nullptr;
  Precision precision = Precision::Fp32; // the arithmetic of pfadn_layers
  std::string override_note; // why tier != detected_tier(), or a bad POLAR_KERNEL_TIER; "" if none
  std::string_view tier_name() const;
  // The tier and, when not fp32, the precision: "avx512", "avx512-bf16".
  std::string name() const;
};

// The best tier this CPU supports, lowered by POLAR_KERNEL_TIER: reads the environment;
// polard calls it once at start-up and logs the result.
KernelSet select_kernel_set();
// The same choice with `requested` standing for POLAR_KERNEL_TIER (null or "" = unset).
KernelSet select_kernel_set(const char *requested);
// Every family of one tier; nullopt where the tier was not compiled or the CPU lacks it.
std::optional<KernelSet> kernel_set_for(CpuTier tier);
// The same in `precision`: nullopt also where that precision cannot run on this tier,
// CPU or build (with_precision() says why).
std::optional<KernelSet> kernel_set_for(CpuTier tier, Precision precision);
// `set` with its PFADN layers in `precision` (the other families unchanged), or an error
// naming what this CPU, build or tier lacks. fp32 always succeeds.
Result<KernelSet> with_precision(const KernelSet &set, Precision precision);

} // namespace polar::kernels

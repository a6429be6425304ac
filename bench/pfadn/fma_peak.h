#pragma once
// Register-only FMA peak of one core: the yardstick of the per-layer GFLOP/s.
#include "kernels/cpu_tier.h"

namespace pfadn_bench {

// GFLOP/s of the best of a few runs, in thread CPU time; 0 where the CPU lacks the ISA
// (and for the generic tier).
double fma_peak_gflops(polar::kernels::CpuTier tier);

} // namespace pfadn_bench

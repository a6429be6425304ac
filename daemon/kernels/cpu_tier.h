#pragma once
// Run-time choice of SIMD tier. Each tier's kernels live in their own folder and are
// compiled with their own flags; the tier is picked once, from what the CPU supports,
// optionally lowered with POLAR_KERNEL_TIER=generic|avx2|avx512 (never raised above
// what the CPU has), and logged by the caller.
#include <optional>
#include <string_view>

namespace polar::kernels {

enum class CpuTier { Generic = 0, Avx2 = 1, Avx512 = 2 };

std::string_view tier_name(CpuTier tier);
std::optional<CpuTier> parse_tier(std::string_view name);

// Highest tier this CPU (and OS) supports: AVX2 needs AVX2+FMA+F16C; AVX-512 needs F, BW, DQ, VL.
CpuTier detected_tier();
// detected_tier(), lowered by POLAR_KERNEL_TIER when set. Evaluated once per process.
CpuTier active_tier();
// Whether a given tier can run here (tests skip the tiers that cannot).
bool tier_supported(CpuTier tier);
// The reason active_tier() differs from detected_tier(), or an invalid POLAR_KERNEL_TIER; empty if none.
std::string_view tier_override_note();

} // namespace polar::kernels

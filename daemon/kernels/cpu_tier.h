#pragma once
// The SIMD tiers and what this CPU supports. Each tier's kernels live in their own folder
// and are compiled with their own flags; kernels/kernel_set.h picks the tier once at
// start-up (POLAR_KERNEL_TIER lowers it) and hands its tables to whoever computes.
#include <optional>
#include <string_view>

namespace polar::kernels {

enum class CpuTier { Generic = 0, Avx2 = 1, Avx512 = 2 };

std::string_view tier_name(CpuTier tier);
std::optional<CpuTier> parse_tier(std::string_view name);

// Highest tier this CPU (and OS) supports: AVX2 needs AVX2+FMA+F16C; AVX-512 needs F, BW, DQ, VL.
CpuTier detected_tier();
// Whether a given tier can run here (tests skip the tiers that cannot).
bool tier_supported(CpuTier tier);
// Whether this CPU has AVX512_BF16 (vcvtneps2bf16, vdpbf16ps: CPUID leaf 7 subleaf 1,
// EAX bit 5) on top of the avx512 tier: what the bf16 PFADN layers need
// (kernels/pfadn_layers_bf16.h).
bool cpu_has_avx512_bf16();

} // namespace polar::kernels

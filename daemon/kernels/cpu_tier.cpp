#include "kernels/cpu_tier.h"

#include <cpuid.h>

namespace polar::kernels {
namespace {

// F16C from CPUID leaf 1 (ECX bit 29): clang 14's __builtin_cpu_supports does not know
// "f16c" (a compile error), so both compilers ask the CPU directly.
bool has_f16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  return __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C) != 0;
}

// AVX512_BF16 from CPUID leaf 7 subleaf 1 (EAX bit 5): neither GCC 12's nor clang 14's
// __builtin_cpu_supports knows "avx512bf16" reliably, so ask the CPU directly. The OS
// side (ZMM state in XCR0) is what the avx512 tier's detection already checked.
bool has_avx512_bf16_bit() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (__get_cpuid_max(0, nullptr) < 7)
    return false;
  __cpuid_count(7, 1, eax, ebx, ecx, edx);
  return (eax & (1u << 5)) != 0;
}

} // namespace

std::string_view tier_name(CpuTier tier) {
  switch (tier) {
  case CpuTier::Generic: return "generic";
  case CpuTier::Avx2: return "avx2";
  case CpuTier::Avx512: return "avx512";
  }
  return "unknown";
}

std::optional<CpuTier> parse_tier(std::string_view name) {
  for (CpuTier t : {CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512})
    if (name == tier_name(t))
      return t;
  return std::nullopt;
}

CpuTier detected_tier() {
  static const CpuTier tier = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
        __builtin_cpu_supports("fma"))
      return CpuTier::Avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && has_f16c())
      return CpuTier::Avx2;
    return CpuTier::Generic;
  }();
  return tier;
}

bool tier_supported(CpuTier tier) { return static_cast<int>(tier) <= static_cast<int>(detected_tier()); }

bool cpu_has_avx512_bf16() {
  static const bool has = detected_tier() == CpuTier::Avx512 && has_avx512_bf16_bit();
  return has;
}

} // namespace polar::kernels

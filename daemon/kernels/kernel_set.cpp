#include "kernels/kernel_set.h"

#include <cstdlib>

namespace polar::kernels {

std::string_view KernelSet::tier_name() const { return kernels::tier_name(tier); }

std::optional<KernelSet> kernel_set_for(CpuTier tier) {
  if (!tier_supported(tier))
    return std::nullopt;
  KernelSet set;
  set.tier = tier;
  switch (tier) {
  case CpuTier::Generic:
    set.polar_math = polar_math_generic();
    set.demosaic_rows = demosaic_rows_generic();
    set.pfadn_layers = pfadn_layers_generic();
    break;
  case CpuTier::Avx2:
    set.polar_math = polar_math_avx2();
    set.demosaic_rows = demosaic_rows_avx2();
    set.pfadn_layers = pfadn_layers_avx2();
    break;
  case CpuTier::Avx512:
    set.polar_math = polar_math_avx512();
    set.demosaic_rows = demosaic_rows_avx512();
    set.pfadn_layers = pfadn_layers_avx512();
    break;
  }
  if (!set.polar_math || !set.demosaic_rows || !set.pfadn_layers)
    return std::nullopt; // this compiler/target did not build (all of) the tier
  return set;
}

KernelSet select_kernel_set(const char *requested) {
  const CpuTier detected = detected_tier();
  CpuTier wanted = detected;
  std::string note;
  if (requested && *requested) {
    const auto parsed = parse_tier(requested);
    if (!parsed) {
      note = std::string("POLAR_KERNEL_TIER='") + requested + "' is not one of generic, avx2, avx512; using " +
             std::string(kernels::tier_name(detected));
    } else if (!tier_supported(*parsed)) {
      note = std::string("POLAR_KERNEL_TIER=") + requested + " is not supported by this CPU; using " +
             std::string(kernels::tier_name(detected));
    } else if (*parsed != detected) {
      wanted = *parsed;
      note = std::string("POLAR_KERNEL_TIER=") + requested + " lowers the kernel tier from " +
             std::string(kernels::tier_name(detected));
    }
  }
  // Walk down to the best tier this build compiled (the generic tier always is).
  for (int t = static_cast<int>(wanted); t >= 0; --t)
    if (auto set = kernel_set_for(static_cast<CpuTier>(t))) {
      if (set->tier != wanted)
        note += std::string(note.empty() ? "" : "; ") + "the " + std::string(kernels::tier_name(wanted)) +
                " kernels were not compiled into this build; using " + std::string(set->tier_name());
      set->override_note = std::move(note);
      return *set;
    }
  // Unreachable: the generic tier is always built and always supported.
  return *kernel_set_for(CpuTier::Generic);
}

KernelSet select_kernel_set() { return select_kernel_set(std::getenv("POLAR_KERNEL_TIER")); }

} // namespace polar::kernels

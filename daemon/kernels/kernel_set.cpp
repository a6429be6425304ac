#include "kernels/kernel_set.h"

#include <cstdlib>

#include "kernels/pfadn_layers_bf16.h"

namespace polar::kernels {

std::string_view KernelSet::tier_name() const { return kernels::tier_name(tier); }

std::string KernelSet::name() const {
  std::string n(tier_name());
  if (precision != Precision::Fp32)
    n += "-" + std::string(precision_name(precision));
  return n;
}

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

Result<KernelSet> with_precision(const KernelSet &set, Precision precision) {
  if (precision == set.precision)
    return set;
  KernelSet out = set;
  out.precision = precision;
  if (precision == Precision::Fp32) {
    auto fp32 = kernel_set_for(set.tier);
    if (!fp32)
      return Status::error("the " + std::string(set.tier_name()) + " kernels cannot run here");
    out.pfadn_layers = fp32->pfadn_layers;
    return out;
  }
  // Precision::Bf16 (the only other one).
  const std::string what = "precision " + std::string(precision_name(precision)) + " ";
  if (set.tier != CpuTier::Avx512)
    return Status::error(what + "needs the avx512 kernel tier; the kernels in use are the " +
                         std::string(set.tier_name()) + " tier's" +
                         (tier_supported(CpuTier::Avx512) ? " (POLAR_KERNEL_TIER lowered it; unset it or use fp32)"
                                                          : " (this CPU has no AVX-512; use fp32)"));
  if (!cpu_has_avx512_bf16())
    return Status::error(what + "needs a CPU with AVX512_BF16 (vdpbf16ps); this CPU has AVX-512 without it: use fp32");
  const PfadnLayerKernels *table = pfadn_layers_avx512_bf16();
  if (!table)
    return Status::error(what + "needs the AVX512_BF16 kernels, which this build did not compile (the compiler "
                                "lacks -mavx512bf16): use fp32");
  out.pfadn_layers = table;
  return out;
}

std::optional<KernelSet> kernel_set_for(CpuTier tier, Precision precision) {
  auto set = kernel_set_for(tier);
  if (!set)
    return std::nullopt;
  auto made = with_precision(*set, precision);
  if (!made.ok())
    return std::nullopt;
  return *made;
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

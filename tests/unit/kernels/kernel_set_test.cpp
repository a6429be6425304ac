// The kernel dispatch (kernels/kernel_set.h): the tier POLAR_KERNEL_TIER asks for is
// taken only when it lowers the detected tier; every other value is noted and ignored;
// every family of a set belongs to the set's tier.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "kernels/kernel_set.h"
#include "kernels/pfadn_layers_bf16.h"

namespace polar::kernels {
namespace {

// Every family of `set` is the table of set.tier.
void expect_one_tier(const KernelSet &set) {
  ASSERT_NE(set.polar_math, nullptr);
  ASSERT_NE(set.demosaic_rows, nullptr);
  ASSERT_NE(set.pfadn_layers, nullptr);
  EXPECT_EQ(set.polar_math->tier, set.tier_name());
  EXPECT_EQ(set.demosaic_rows->tier, set.tier_name());
  EXPECT_EQ(std::string(set.pfadn_layers->name), set.tier_name());
  EXPECT_TRUE(tier_supported(set.tier));
}

TEST(KernelSet, UnsetOrEmptySelectsTheDetectedTierWithoutANote) {
  for (const char *requested : {static_cast<const char *>(nullptr), ""}) {
    const KernelSet set = select_kernel_set(requested);
    expect_one_tier(set);
    EXPECT_EQ(set.tier, detected_tier()); // every tier is compiled by this project's toolchain
    EXPECT_EQ(set.override_note, "");
  }
}

TEST(KernelSet, ALowerTierIsTakenAndNoted) {
  for (CpuTier t : {CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512}) {
    if (!tier_supported(t))
      continue;
    const std::string name(tier_name(t));
    const KernelSet set = select_kernel_set(name.c_str());
    expect_one_tier(set);
    EXPECT_EQ(set.tier, t) << name;
    if (t == detected_tier())
      EXPECT_EQ(set.override_note, "") << name;
    else
      EXPECT_NE(set.override_note.find("lowers the kernel tier from " + std::string(tier_name(detected_tier()))),
                std::string::npos)
          << set.override_note;
  }
}

TEST(KernelSet, AHigherTierThanTheCpuHasIsNeverTaken) {
  if (detected_tier() == CpuTier::Avx512)
    GTEST_SKIP() << "this CPU has the highest tier";
  const KernelSet set = select_kernel_set("avx512");
  expect_one_tier(set);
  EXPECT_EQ(set.tier, detected_tier());
  EXPECT_NE(set.override_note.find("not supported by this CPU"), std::string::npos) << set.override_note;
}

TEST(KernelSet, AnInvalidValueIsNotedAndIgnored) {
  const KernelSet set = select_kernel_set("sse9");
  expect_one_tier(set);
  EXPECT_EQ(set.tier, detected_tier());
  EXPECT_NE(set.override_note.find("POLAR_KERNEL_TIER='sse9' is not one of generic, avx2, avx512"), std::string::npos)
      << set.override_note;
}

TEST(KernelSet, SelectReadsTheEnvironment) {
  const char *env = std::getenv("POLAR_KERNEL_TIER");
  const KernelSet from_env = select_kernel_set();
  const KernelSet explicit_value = select_kernel_set(env);
  EXPECT_EQ(from_env.tier, explicit_value.tier);
  EXPECT_EQ(from_env.override_note, explicit_value.override_note);
  expect_one_tier(from_env);
}

TEST(KernelSet, EveryTierThisCpuRunsHasAFullSet) {
  for (CpuTier t : {CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512}) {
    const auto set = kernel_set_for(t);
    if (!tier_supported(t)) {
      EXPECT_FALSE(set.has_value()) << tier_name(t);
      continue;
    }
    ASSERT_TRUE(set.has_value()) << tier_name(t) << " is supported but not compiled";
    EXPECT_EQ(set->tier, t);
    EXPECT_EQ(set->override_note, "");
    expect_one_tier(*set);
  }
  ASSERT_TRUE(kernel_set_for(CpuTier::Generic).has_value()) << "the generic tier must always be built";
  EXPECT_EQ(kernel_set_for(CpuTier::Generic)->polar_math, polar_math_generic());
  EXPECT_EQ(kernel_set_for(CpuTier::Generic)->demosaic_rows, demosaic_rows_generic());
  EXPECT_EQ(kernel_set_for(CpuTier::Generic)->pfadn_layers, pfadn_layers_generic());
}

TEST(KernelSet, Fp32IsEveryTiersOwnTable) {
  for (CpuTier t : {CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512}) {
    const auto set = kernel_set_for(t, Precision::Fp32);
    if (!tier_supported(t)) {
      EXPECT_FALSE(set.has_value());
      continue;
    }
    ASSERT_TRUE(set.has_value());
    EXPECT_EQ(set->precision, Precision::Fp32);
    EXPECT_EQ(set->pfadn_layers, kernel_set_for(t)->pfadn_layers);
    EXPECT_EQ(set->name(), tier_name(t));
    expect_one_tier(*set);
  }
  EXPECT_EQ(select_kernel_set(nullptr).precision, Precision::Fp32);
}

TEST(KernelSet, Bf16IsTheAvx512SetWithTheBf16LayersOrAnErrorSayingWhy) {
  const bool runnable = cpu_has_avx512_bf16() && pfadn_layers_avx512_bf16() != nullptr;
  if (tier_supported(CpuTier::Avx512)) {
    const KernelSet avx512 = *kernel_set_for(CpuTier::Avx512);
    const auto bf16 = with_precision(avx512, Precision::Bf16);
    EXPECT_EQ(bf16.ok(), runnable) << bf16.message();
    EXPECT_EQ(kernel_set_for(CpuTier::Avx512, Precision::Bf16).has_value(), runnable);
    if (bf16.ok()) {
      EXPECT_EQ(bf16->tier, CpuTier::Avx512);
      EXPECT_EQ(bf16->precision, Precision::Bf16);
      EXPECT_EQ(bf16->name(), "avx512-bf16");
      EXPECT_EQ(bf16->pfadn_layers, pfadn_layers_avx512_bf16());
      EXPECT_EQ(std::string(bf16->pfadn_layers->name), "avx512-bf16");
      EXPECT_EQ(bf16->polar_math, avx512.polar_math); // the other families unchanged
      EXPECT_EQ(bf16->demosaic_rows, avx512.demosaic_rows);
      // ... and back.
      const auto fp32 = with_precision(*bf16, Precision::Fp32);
      ASSERT_TRUE(fp32.ok());
      EXPECT_EQ(fp32->pfadn_layers, avx512.pfadn_layers);
      EXPECT_EQ(fp32->precision, Precision::Fp32);
    } else {
      EXPECT_NE(bf16.message().find("precision bf16 needs"), std::string::npos) << bf16.message();
    }
  }
  // Below avx512 bf16 never runs, and the error says which tier is in use and why.
  for (CpuTier t : {CpuTier::Generic, CpuTier::Avx2}) {
    if (!tier_supported(t))
      continue;
    EXPECT_FALSE(kernel_set_for(t, Precision::Bf16).has_value());
    const auto refused = with_precision(*kernel_set_for(t), Precision::Bf16);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.message().find("precision bf16 needs the avx512 kernel tier; the kernels in use are the " +
                                     std::string(tier_name(t)) + " tier's"),
              std::string::npos)
        << refused.message();
  }
}

TEST(KernelSet, Avx512Bf16DetectionImpliesTheAvx512Tier) {
  if (cpu_has_avx512_bf16()) {
    EXPECT_EQ(detected_tier(), CpuTier::Avx512);
  }
}

} // namespace
} // namespace polar::kernels

// The kernel dispatch (kernels/kernel_set.h): the tier POLAR_KERNEL_TIER asks for is
// taken only when it lowers the detected tier; every other value is noted and ignored;
// every family of a set belongs to the set's tier.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "kernels/kernel_set.h"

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

} // namespace
} // namespace polar::kernels

// [demosaic] overload (latest | queue) and precision (fp32 | bf16): parsed, listed in the
// effective entries, and refused with the key, the value and what is accepted.
#include "config/daemon_config.h"

#include <gtest/gtest.h>

namespace polar {
namespace {

std::string entry(const DaemonConfig &c, const std::string &key) {
  for (const auto &e : config_entries(c))
    if (e.section == "demosaic" && e.key == key)
      return e.value;
  return "<absent>";
}

TEST(DemosaicOverloadConfig, LatestFrameWinsAndFp32AreTheDefaults) {
  auto c = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->queue.overload, OverloadPolicy::Latest);
  EXPECT_EQ(c->demosaic.precision, kernels::Precision::Fp32);
  EXPECT_EQ(entry(*c, "overload"), "latest");
  EXPECT_EQ(entry(*c, "precision"), "fp32");
}

TEST(DemosaicOverloadConfig, QueueAndBf16Parse) {
  auto c = parse_daemon_config("[camera]\nserial=A\n[demosaic]\noverload = queue\nprecision = bf16\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->queue.overload, OverloadPolicy::Queue);
  EXPECT_EQ(c->demosaic.precision, kernels::Precision::Bf16);
  EXPECT_EQ(entry(*c, "overload"), "queue");
  EXPECT_EQ(entry(*c, "precision"), "bf16");
  EXPECT_STREQ(overload_policy_name(OverloadPolicy::Latest), "latest");
  EXPECT_STREQ(overload_policy_name(OverloadPolicy::Queue), "queue");
}

TEST(DemosaicOverloadConfig, BadOverloadNamesKeyValueAndChoices) {
  auto c = parse_daemon_config("[camera]\nserial=A\n[demosaic]\noverload = newest\n", "t.conf");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.message(), "t.conf: [demosaic] overload = 'newest' is invalid: expected one of latest, queue");
}

TEST(DemosaicOverloadConfig, BadPrecisionNamesKeyValueAndChoices) {
  auto c = parse_daemon_config("[camera]\nserial=A\n[demosaic]\nprecision = fp16\n", "t.conf");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.message(), "t.conf: [demosaic] precision = 'fp16' is invalid: expected one of fp32, bf16");
}

TEST(DemosaicOverloadConfig, Int8SaysItIsNotInThisBuild) {
  auto c = parse_daemon_config("[camera]\nserial=A\n[demosaic]\nprecision = int8\n", "t.conf");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.message().find("[demosaic] precision = 'int8'"), std::string::npos) << c.message();
  EXPECT_NE(c.message().find("int8 is not available in this build"), std::string::npos) << c.message();
}

} // namespace
} // namespace polar

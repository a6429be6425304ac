// The denial log's rate limit (security/denial_log.h): once per key and window, the next
// line counting what was not logged; bounded however many keys are refused.
#include "security/denial_log.h"

#include <gtest/gtest.h>

namespace polar::security {
namespace {

using namespace std::chrono_literals;
const DenialLog::Clock::time_point t0{};

TEST(DenialLog, OneLinePerKeyAndMinuteCountingTheRest) {
  DenialLog log;
  EXPECT_EQ(log.note("k", t0), 0u);
  EXPECT_EQ(log.note("k", t0 + 1s), std::nullopt);
  EXPECT_EQ(log.note("k", t0 + 59s), std::nullopt);
  EXPECT_EQ(log.note("other", t0 + 2s), 0u) << "another key has its own minute";
  EXPECT_EQ(log.note("k", t0 + 60s), 2u) << "the two refusals not logged";
  EXPECT_EQ(log.note("k", t0 + 61s), std::nullopt);
  EXPECT_EQ(log.note("k", t0 + 10min), 1u);
  EXPECT_EQ(log.note("k", t0 + 20min), 0u);
}

TEST(DenialLog, ManyKeysShareOneEntryWhileTheTableIsFull) {
  DenialLog log(60s, 2);
  EXPECT_EQ(log.note("a", t0), 0u);
  EXPECT_EQ(log.note("b", t0), 0u);
  EXPECT_EQ(log.note("c", t0 + 1s), 0u) << "first of the other keys";
  EXPECT_EQ(log.note("d", t0 + 2s), std::nullopt);
  EXPECT_EQ(log.note("e", t0 + 3s), std::nullopt);
  EXPECT_EQ(log.tracked_keys(), 3u) << "a, b and the other keys";
  EXPECT_EQ(log.note("a", t0 + 4s), std::nullopt) << "a known key keeps its entry";
  // A minute on, b said everything: it is forgotten and f gets a place of its own; a has
  // a refusal to report and stays.
  EXPECT_EQ(log.note("f", t0 + 61s), 0u);
  EXPECT_EQ(log.note("f", t0 + 62s), std::nullopt);
  EXPECT_EQ(log.note("a", t0 + 63s), 1u);
  EXPECT_EQ(log.note("g", t0 + 64s), 2u) << "the other keys' entry: d and e were not logged";
  EXPECT_LE(log.tracked_keys(), 3u);
}

} // namespace
} // namespace polar::security

// --at TIME, trigger ids and UTC text (client/trigger_time.h, client/trigger_options.h).
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "trigger_options.h"
#include "trigger_time.h"

namespace polarctl {
namespace {

constexpr std::uint64_t kNow = 1'734'500'000'000'000'000ULL;

std::uint64_t at(const std::string &text) {
  auto r = parse_trigger_time(text, kNow);
  EXPECT_TRUE(r.ok()) << text << ": " << r.message();
  return r.ok() ? *r : 0;
}

std::string refusal(const std::string &text) {
  auto r = parse_trigger_time(text, kNow);
  EXPECT_FALSE(r.ok()) << text << " accepted as " << (r.ok() ? *r : 0);
  return r.message();
}

TEST(TriggerTime, RelativeSecondsAfterNow) {
  EXPECT_EQ(at("+0.5"), kNow + 500'000'000ULL);
  EXPECT_EQ(at("+2"), kNow + 2'000'000'000ULL);
  EXPECT_EQ(at("+0"), kNow);
  EXPECT_EQ(at("+.25"), kNow + 250'000'000ULL);
  EXPECT_EQ(at("+1."), kNow + 1'000'000'000ULL);
  EXPECT_EQ(at("+10"), kNow + 10'000'000'000ULL);
  EXPECT_EQ(at("+0.000000001"), kNow + 1);
}

TEST(TriggerTime, AbsoluteNanosecondsAsGiven) {
  EXPECT_EQ(at("1734500000123456789"), 1734500000123456789ULL);
  EXPECT_EQ(at("0"), 0u) << "0 is 'at once'";
  EXPECT_EQ(at("18446744073709551615"), 18446744073709551615ULL);
}

TEST(TriggerTime, RefusalsSayWhatIsAccepted) {
  for (const char *bad : {"", "+", "+.", "+-1", "-1", "+1e3", "+0x10", "+nan", "+inf", "+ 1", "1.5", "now", "+1s",
                          "18446744073709551616", "12a", " 1734500000123456789"})
    EXPECT_NE(refusal(bad).find("expected +SECONDS"), std::string::npos) << bad;
  EXPECT_NE(refusal("+10.5").find("at most 10 s ahead"), std::string::npos);
  EXPECT_NE(refusal("+11").find("at most 10 s ahead"), std::string::npos);
  EXPECT_NE(refusal("+1000").find("expected +SECONDS"), std::string::npos);
  // Seconds or milliseconds since the epoch where ns are meant.
  EXPECT_NE(refusal("1734500000").find("before 2001"), std::string::npos);
  EXPECT_NE(refusal("1734500000123").find("seconds or ms given for ns"), std::string::npos);
}

TEST(TriggerTime, UtcTextWithNanoseconds) {
  EXPECT_EQ(utc_text(1734500000123456789ULL), "2024-12-18T05:33:20.123456789Z");
  EXPECT_EQ(utc_text(1'000'000'000ULL), "1970-01-01T00:00:01.000000000Z");
  EXPECT_EQ(utc_text(0), "-");
}

TEST(TriggerTime, RandomIdsAreNonZeroAndDistinct) {
  std::set<std::uint64_t> ids;
  for (int i = 0; i < 1000; ++i) {
    const auto id = random_trigger_id();
    EXPECT_NE(id, 0u);
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000u);
}

TEST(TriggerTime, RealtimeIsTheUnixEpochClock) {
  const auto now = realtime_ns();
  EXPECT_GT(now, 1'700'000'000'000'000'000ULL);
  EXPECT_LT(now, 4'000'000'000'000'000'000ULL);
}

TEST(TriggerId, DigitsFromOneToTheLargest64BitNumber) {
  EXPECT_EQ(*parse_trigger_id("7"), 7u);
  EXPECT_EQ(*parse_trigger_id("18446744073709551615"), 18446744073709551615ULL);
  for (const char *bad : {"", "0", "-1", "+1", "1.0", "0x10", "18446744073709551616", "7 "}) {
    auto r = parse_trigger_id(bad);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("[1, 18446744073709551615]"), std::string::npos) << r.message();
  }
}

} // namespace
} // namespace polarctl

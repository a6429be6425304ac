// realtime_ns() (core/clock.h) is the wall clock in nanoseconds since the epoch.
#include <chrono>
#include <cstdint>

#include <gtest/gtest.h>

#include "core/clock.h"

namespace polar {
namespace {

std::int64_t system_clock_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

TEST(Clock, RealtimeNsIsTheSystemClockInNanoseconds) {
  const std::int64_t before = system_clock_ns();
  const std::int64_t now = std::int64_t(realtime_ns());
  const std::int64_t after = system_clock_ns();
  EXPECT_LE(before, now);
  EXPECT_LE(now, after);
  EXPECT_GT(now, std::int64_t(1'600'000'000) * 1'000'000'000) << "after September 2020: nanoseconds, not seconds";
}

} // namespace
} // namespace polar

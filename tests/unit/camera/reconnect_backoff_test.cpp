// The reconnect backoff schedule: doubling from the initial delay, capped, reset.
#include <gtest/gtest.h>

#include <vector>

#include "camera/reconnect_backoff.h"

namespace polar::camera {
namespace {

std::vector<double> schedule(ReconnectBackoff &b, int n) {
  std::vector<double> out;
  for (int i = 0; i < n; ++i)
    out.push_back(b.next().count());
  return out;
}

TEST(ReconnectBackoff, DoublesUpToTheCap) {
  ReconnectBackoff b(std::chrono::duration<double>(0.25), std::chrono::duration<double>(10.0));
  const std::vector<double> expected = {0.25, 0.5, 1, 2, 4, 8, 10, 10, 10};
  const std::vector<double> got = schedule(b, int(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_DOUBLE_EQ(got[i], expected[i]) << "attempt " << i;
  EXPECT_EQ(b.attempts(), int(expected.size()));
  EXPECT_TRUE(b.at_cap());
}

TEST(ReconnectBackoff, ResetStartsOver) {
  ReconnectBackoff b(std::chrono::duration<double>(0.5), std::chrono::duration<double>(3.0));
  schedule(b, 5);
  b.reset();
  EXPECT_EQ(b.attempts(), 0);
  EXPECT_FALSE(b.at_cap());
  const std::vector<double> got = schedule(b, 4);
  EXPECT_DOUBLE_EQ(got[0], 0.5);
  EXPECT_DOUBLE_EQ(got[1], 1.0);
  EXPECT_DOUBLE_EQ(got[2], 2.0);
  EXPECT_DOUBLE_EQ(got[3], 3.0);
}

TEST(ReconnectBackoff, CapBelowInitialAndOddFactors) {
  // A cap below the initial delay means "always the initial delay".
  ReconnectBackoff small(std::chrono::duration<double>(2.0), std::chrono::duration<double>(1.0));
  for (double d : schedule(small, 3))
    EXPECT_DOUBLE_EQ(d, 2.0);
  // A factor below 1 would shrink the delays: clamped to 1 (constant).
  ReconnectBackoff flat(std::chrono::duration<double>(0.3), std::chrono::duration<double>(5.0), 0.5);
  for (double d : schedule(flat, 3))
    EXPECT_DOUBLE_EQ(d, 0.3);
  // Zero or negative delays would busy-loop: clamped to 1 ms.
  ReconnectBackoff zero(std::chrono::duration<double>(0.0), std::chrono::duration<double>(-1.0));
  EXPECT_DOUBLE_EQ(zero.next().count(), 0.001);
  // Factor 3.
  ReconnectBackoff triple(std::chrono::duration<double>(1.0), std::chrono::duration<double>(20.0), 3.0);
  const std::vector<double> got = schedule(triple, 5);
  const std::vector<double> expected = {1, 3, 9, 20, 20};
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_DOUBLE_EQ(got[i], expected[i]) << "attempt " << i;
}

} // namespace
} // namespace polar::camera

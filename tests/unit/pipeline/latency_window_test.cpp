#include "pipeline/latency_window.h"

#include <gtest/gtest.h>

namespace polar {
namespace {

constexpr std::uint64_t kMs = 1'000'000;

TEST(LatencyWindow, HistogramBoundsAreFixed) {
  // /metrics' le labels and every fleet's dashboards depend on these: never change them.
  const std::array<double, 12> expected = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000};
  EXPECT_EQ(kLatencyBucketsMs, expected);
}

TEST(LatencyWindow, HistogramIsCumulativeWithValuesOnABoundInsideIt) {
  LatencyWindow w;
  w.add(0);             // <= 1 ms
  w.add(1 * kMs);       // exactly on 1 ms: in the 1 ms bucket (le = "less or equal")
  w.add(1 * kMs + 1);   // just above: 2 ms
  w.add(7 * kMs);       // 10 ms
  w.add(5000 * kMs);    // on the last bound
  w.add(6000 * kMs);    // above every bound: in count only
  const auto s = w.summary();
  const std::array<std::uint64_t, 12> expected = {2, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5};
  EXPECT_EQ(s.buckets, expected);
  EXPECT_EQ(s.count, 6u);
  EXPECT_EQ(s.sum_ns, 0 + 1 * kMs + 1 * kMs + 1 + 7 * kMs + 5000 * kMs + 6000 * kMs);
  EXPECT_EQ(s.samples, 6u);
  EXPECT_EQ(s.max, 6000 * kMs);
}

TEST(LatencyWindow, HistogramCountsEveryValueSinceStartWhileTheWindowKeepsTheRecentOnes) {
  LatencyWindow w;
  for (std::size_t i = 0; i < LatencyWindow::kCapacity; ++i)
    w.add(100 * kMs); // these leave the window ...
  for (std::size_t i = 0; i < LatencyWindow::kCapacity; ++i)
    w.add(3 * kMs);
  const auto s = w.summary();
  EXPECT_EQ(s.samples, LatencyWindow::kCapacity);
  EXPECT_EQ(s.max, 3 * kMs) << "the window holds the recent values only";
  EXPECT_EQ(s.count, 2 * LatencyWindow::kCapacity) << "... but the histogram keeps them";
  EXPECT_EQ(s.buckets[1], 0u);                          // <= 2 ms
  EXPECT_EQ(s.buckets[2], LatencyWindow::kCapacity);     // <= 5 ms
  EXPECT_EQ(s.buckets[6], 2 * LatencyWindow::kCapacity); // <= 100 ms
  EXPECT_EQ(s.sum_ns, LatencyWindow::kCapacity * 103 * kMs);
}

TEST(LatencyWindow, EmptySummaryHasAnEmptyHistogram) {
  const auto s = LatencyWindow().summary();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.sum_ns, 0u);
  for (auto b : s.buckets)
    EXPECT_EQ(b, 0u);
}

} // namespace
} // namespace polar

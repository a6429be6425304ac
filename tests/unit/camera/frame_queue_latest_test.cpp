// FrameQueue::pop_latest: the latest-frame-wins intake of the pipeline ([demosaic] overload =
// latest). It takes the newest queued frame, discards the older ones (reported, not counted as
// drops), never hands out a frame older than one taken before, and keeps recycling storage.
#include <gtest/gtest.h>

#include <thread>

#include "camera/frame_queue.h"

namespace polar::camera {
namespace {

using namespace std::chrono_literals;

void produce(FrameQueue &q, RawFrame &spare, std::uint64_t sequence) {
  spare.sequence = sequence;
  spare.data.assign(32, std::uint8_t(sequence));
  q.push(spare);
}

TEST(FrameQueueLatest, TakesTheNewestAndSkipsTheOlder) {
  FrameQueue q(4);
  RawFrame spare, out;
  for (std::uint64_t i = 1; i <= 3; ++i)
    produce(q, spare, i);
  std::uint64_t skipped = 99;
  ASSERT_TRUE(q.pop_latest(out, 0ms, skipped));
  EXPECT_EQ(out.sequence, 3u);
  EXPECT_EQ(out.data.front(), 3);
  EXPECT_EQ(skipped, 2u);
  EXPECT_EQ(q.size(), 0);
  EXPECT_EQ(q.dropped(), 0u) << "skipped frames are the caller's to count, not queue drops";
  EXPECT_FALSE(q.pop_latest(out, 1ms, skipped));
  EXPECT_EQ(skipped, 0u);
}

TEST(FrameQueueLatest, OneQueuedFrameIsTakenWithoutSkips) {
  FrameQueue q(4);
  RawFrame spare, out;
  produce(q, spare, 7);
  std::uint64_t skipped = 99;
  ASSERT_TRUE(q.pop_latest(out, 0ms, skipped));
  EXPECT_EQ(out.sequence, 7u);
  EXPECT_EQ(skipped, 0u);
}

TEST(FrameQueueLatest, WorksAcrossTheRingsWrapAndAfterOverflow) {
  FrameQueue q(3);
  RawFrame spare, out;
  std::uint64_t next = 1, last_taken = 0, skipped_total = 0, taken = 0;
  for (int round = 0; round < 50; ++round) {
    const int n = 1 + round % 5; // up to 5 into a queue of 3: overflow drops the oldest
    for (int i = 0; i < n; ++i)
      produce(q, spare, next++);
    std::uint64_t skipped = 0;
    ASSERT_TRUE(q.pop_latest(out, 0ms, skipped));
    EXPECT_EQ(out.sequence, next - 1) << "the newest frame pushed";
    EXPECT_GT(out.sequence, last_taken) << "never older than one taken before";
    EXPECT_EQ(out.data.front(), std::uint8_t(out.sequence));
    last_taken = out.sequence;
    skipped_total += skipped;
    ++taken;
    EXPECT_EQ(q.size(), 0);
  }
  // Every frame pushed was taken, skipped or dropped by the full queue: none twice, none lost.
  EXPECT_EQ(taken + skipped_total + q.dropped(), next - 1);
}

TEST(FrameQueueLatest, PopAfterPopLatestSeesOnlyNewFrames) {
  FrameQueue q(4);
  RawFrame spare, out;
  produce(q, spare, 1);
  produce(q, spare, 2);
  std::uint64_t skipped = 0;
  ASSERT_TRUE(q.pop_latest(out, 0ms, skipped));
  produce(q, spare, 3);
  produce(q, spare, 4);
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 3u);
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 4u);
  EXPECT_FALSE(q.pop(out, 0ms));
}

TEST(FrameQueueLatest, WaitsForAFrameAndWakesOnClose) {
  FrameQueue q(2);
  RawFrame out;
  std::uint64_t skipped = 0;
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    RawFrame f;
    f.sequence = 5;
    q.push(f);
  });
  ASSERT_TRUE(q.pop_latest(out, 5s, skipped));
  EXPECT_EQ(out.sequence, 5u);
  producer.join();
  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    q.close();
  });
  EXPECT_FALSE(q.pop_latest(out, 5s, skipped));
  closer.join();
}

} // namespace
} // namespace polar::camera

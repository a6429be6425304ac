// The camera's frame hand-off: bounded, drops counted by policy, storage recycled by
// swapping (no allocation after warm-up), close() wakes consumers.
#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

#include "camera/frame_queue.h"

namespace polar::camera {
namespace {

using namespace std::chrono_literals;

RawFrame frame_with(std::uint64_t sequence, std::size_t bytes = 64) {
  RawFrame f;
  f.sequence = sequence;
  f.data.assign(bytes, std::uint8_t(sequence));
  return f;
}

// Produces frames like the supervisor does: refill the storage the queue handed back.
void produce(FrameQueue &q, RawFrame &spare, std::uint64_t sequence, std::size_t bytes = 64) {
  spare.sequence = sequence;
  spare.data.resize(bytes);
  std::fill(spare.data.begin(), spare.data.end(), std::uint8_t(sequence));
  q.push(spare);
}

TEST(FrameQueue, DropOldestKeepsTheNewest) {
  FrameQueue q(3, DropPolicy::DropOldest);
  RawFrame spare;
  for (std::uint64_t i = 1; i <= 10; ++i)
    produce(q, spare, i);
  EXPECT_EQ(q.size(), 3);
  EXPECT_EQ(q.dropped(), 7u);
  RawFrame out;
  for (std::uint64_t expected : {8u, 9u, 10u}) {
    ASSERT_TRUE(q.pop(out, 0ms));
    EXPECT_EQ(out.sequence, expected);
    EXPECT_EQ(out.data.front(), std::uint8_t(expected));
  }
  EXPECT_FALSE(q.pop(out, 1ms));
}

TEST(FrameQueue, DropNewestKeepsWhatIsQueued) {
  FrameQueue q(2, DropPolicy::DropNewest);
  RawFrame f = frame_with(1);
  EXPECT_TRUE(q.push(f));
  f = frame_with(2);
  EXPECT_TRUE(q.push(f));
  f = frame_with(3);
  EXPECT_FALSE(q.push(f));
  EXPECT_EQ(f.sequence, 3u) << "a rejected frame stays with the producer";
  EXPECT_EQ(q.dropped(), 1u);
  RawFrame out;
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 1u);
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 2u);
}

TEST(FrameQueue, CapacityIsAtLeastOne) {
  FrameQueue q(0);
  EXPECT_EQ(q.capacity(), 1);
  RawFrame f = frame_with(1);
  EXPECT_TRUE(q.push(f));
  f = frame_with(2);
  EXPECT_FALSE(q.push(f));
  RawFrame out;
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 2u);
}

TEST(FrameQueue, StorageIsRecycledNotAllocated) {
  // After warm-up the same few buffers circulate between producer, queue and consumer,
  // whether the consumer keeps up or not.
  constexpr int kCapacity = 3;
  constexpr std::size_t kBytes = 4096;
  FrameQueue q(kCapacity);
  RawFrame spare, out;
  std::set<const std::uint8_t *> buffers;
  std::uint64_t seq = 0;
  for (int round = 0; round < 200; ++round) {
    const int pushes = 1 + round % 5; // sometimes faster than the consumer
    for (int i = 0; i < pushes; ++i)
      produce(q, spare, ++seq, kBytes);
    if (q.pop(out, 0ms)) {
      buffers.insert(out.data.data());
      EXPECT_EQ(out.data.size(), kBytes);
      EXPECT_EQ(out.data.front(), std::uint8_t(out.sequence));
    }
    if (spare.data.capacity() > 0)
      buffers.insert(spare.data.data());
  }
  // capacity slots + the producer's spare + the consumer's frame.
  EXPECT_LE(buffers.size(), std::size_t(kCapacity + 2));
  EXPECT_LE(q.size(), kCapacity);
}

TEST(FrameQueue, PopTimesOutAndCloseWakesWaiters) {
  FrameQueue q(2);
  RawFrame out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(q.pop(out, 30ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 25ms);

  std::atomic<bool> returned{false};
  std::thread waiter([&] {
    RawFrame f;
    EXPECT_FALSE(q.pop(f, 10s));
    returned = true;
  });
  std::this_thread::sleep_for(20ms);
  q.close();
  waiter.join();
  EXPECT_TRUE(returned);
}

TEST(FrameQueue, QueuedFramesSurviveCloseAndClearDiscards) {
  FrameQueue q(4);
  RawFrame f = frame_with(1);
  q.push(f);
  f = frame_with(2);
  q.push(f);
  q.close();
  RawFrame out;
  ASSERT_TRUE(q.pop(out, 0ms));
  EXPECT_EQ(out.sequence, 1u);
  q.clear();
  EXPECT_EQ(q.size(), 0);
  EXPECT_FALSE(q.pop(out, 0ms));
}

TEST(FrameQueue, ConcurrentProducerAndConsumerLoseNothingUncounted) {
  FrameQueue q(2, DropPolicy::DropOldest);
  constexpr std::uint64_t kFrames = 5000;
  std::atomic<bool> done{false};
  std::uint64_t received = 0, last = 0;
  bool ordered = true;
  std::thread consumer([&] {
    RawFrame out;
    while (!done || q.size() > 0) {
      if (q.pop(out, 1ms)) {
        ++received;
        ordered &= out.sequence > last;
        last = out.sequence;
      }
    }
  });
  RawFrame spare;
  for (std::uint64_t i = 1; i <= kFrames; ++i)
    produce(q, spare, i, 256);
  done = true;
  consumer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(received + q.dropped(), kFrames);
}

} // namespace
} // namespace polar::camera

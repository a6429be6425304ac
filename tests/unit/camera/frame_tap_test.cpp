// The camera's frame tap (camera/frame_tap.h): it sees every frame pushed into the queue,
// also those the full queue then drops, and clear() waits for a call in progress.
#include <atomic>
#include <chrono>
#include <gtest/gtest.h>
#include <thread>
#include <vector>

#include "camera/frame_queue.h"

namespace polar::camera {
namespace {

using namespace std::chrono_literals;

TEST(FrameTap, SeesEveryPushedFrameAlsoThoseTheFullQueueDrops) {
  FrameQueue queue(2, DropPolicy::DropOldest);
  std::vector<std::uint64_t> seen;
  queue.tap().set([&](const RawFrame &f) { seen.push_back(f.sequence); });
  EXPECT_TRUE(queue.tap().active());
  RawFrame f;
  for (std::uint64_t s = 1; s <= 5; ++s) {
    f.sequence = s;
    queue.push(f);
  }
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(queue.dropped(), 3u) << "the queue dropped three, the tap saw them all";
  queue.tap().clear();
  EXPECT_FALSE(queue.tap().active());
  f.sequence = 6;
  queue.push(f);
  EXPECT_EQ(seen.size(), 5u) << "nothing after clear()";
}

TEST(FrameTap, ClearWaitsForTheCallInProgress) {
  FrameTap tap;
  std::atomic<bool> inside{false}, finished{false};
  tap.set([&](const RawFrame &) {
    inside = true;
    std::this_thread::sleep_for(200ms);
    finished = true;
  });
  std::thread producer([&] { tap.deliver(RawFrame{}); });
  while (!inside)
    std::this_thread::yield();
  tap.clear();
  EXPECT_TRUE(finished) << "clear() returned while the callback still ran";
  producer.join();
}

} // namespace
} // namespace polar::camera

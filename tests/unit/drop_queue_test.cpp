#include "pipeline/drop_queue.h"

#include <atomic>
#include <gtest/gtest.h>
#include <memory>
#include <thread>
#include <vector>

namespace polar {
namespace {

using namespace std::chrono_literals;

TEST(DropQueue, DropOldestKeepsTheNewestItems) {
  DropQueue<int> q(3, OverflowPolicy::DropOldest);
  for (int i = 0; i < 10; ++i)
    EXPECT_TRUE(q.push(i));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(*q.pop(0ms), 7);
  EXPECT_EQ(*q.pop(0ms), 8);
  EXPECT_EQ(*q.pop(0ms), 9);
  EXPECT_FALSE(q.pop(1ms).has_value());
}

TEST(DropQueue, DropNewestKeepsWhatIsQueued) {
  DropQueue<int> q(2, OverflowPolicy::DropNewest);
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  EXPECT_FALSE(q.push(3));
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(*q.pop(0ms), 1);
  EXPECT_EQ(*q.pop(0ms), 2);
}

TEST(DropQueue, EvictedItemsAreReleased) {
  DropQueue<std::shared_ptr<int>> q(1, OverflowPolicy::DropOldest);
  auto first = std::make_shared<int>(1);
  q.push(first);
  q.push(std::make_shared<int>(2));
  EXPECT_EQ(first.use_count(), 1); // the queue no longer holds it
}

TEST(DropQueue, CloseWakesWaitersAndRefusesPushes) {
  DropQueue<int> q(4, OverflowPolicy::DropOldest);
  std::thread waiter([&] { EXPECT_FALSE(q.pop(10s).has_value()); });
  std::this_thread::sleep_for(20ms);
  q.close();
  waiter.join();
  EXPECT_FALSE(q.push(1));
}

TEST(DropQueue, ConcurrentProducersAndConsumersLoseNothingUncounted) {
  DropQueue<int> q(8, OverflowPolicy::DropOldest);
  std::atomic<int> consumed{0};
  std::atomic<bool> closed{false};
  std::vector<std::thread> threads;
  for (int c = 0; c < 2; ++c)
    threads.emplace_back([&] {
      for (;;) {
        if (q.pop(50ms))
          ++consumed;
        else if (closed)
          break;
      }
    });
  for (int p = 0; p < 3; ++p)
    threads.emplace_back([&] {
      for (int i = 0; i < 5000; ++i)
        q.push(i);
    });
  for (std::size_t i = 2; i < threads.size(); ++i)
    threads[i].join();
  q.close();
  closed = true;
  threads[0].join();
  threads[1].join();
  EXPECT_EQ(std::uint64_t(consumed.load()) + q.dropped(), 15000u);
  EXPECT_EQ(q.pushed(), 15000u);
}

} // namespace
} // namespace polar

#include "pipeline/bounded_queue.h"

#include <atomic>
#include <gtest/gtest.h>
#include <memory>
#include <thread>
#include <vector>

namespace polar {
namespace {

using namespace std::chrono_literals;

TEST(BoundedQueue, FirstInFirstOut) {
  BoundedQueue<int> q(3);
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(q.push(i));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(*q.pop(0ms), 0);
  EXPECT_EQ(*q.pop(0ms), 1);
  EXPECT_EQ(*q.pop(0ms), 2);
  EXPECT_FALSE(q.pop(1ms).has_value());
}

TEST(BoundedQueue, AFullQueueRefusesWithoutBlockingAndKeepsWhatIsQueued) {
  BoundedQueue<std::shared_ptr<int>> q(2);
  EXPECT_TRUE(q.push(std::make_shared<int>(1)));
  EXPECT_TRUE(q.push(std::make_shared<int>(2)));
  auto third = std::make_shared<int>(3);
  EXPECT_FALSE(q.push(third));
  EXPECT_EQ(third.use_count(), 1) << "a refused item is not kept";
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(**q.pop(0ms), 1);
  EXPECT_TRUE(q.push(third)) << "room again after a pop";
  EXPECT_EQ(**q.pop(0ms), 2);
  EXPECT_EQ(**q.pop(0ms), 3);
}

TEST(BoundedQueue, ZeroCapacityMeansOne) {
  BoundedQueue<int> q(0);
  EXPECT_EQ(q.capacity(), 1u);
  EXPECT_TRUE(q.push(1));
  EXPECT_FALSE(q.push(2));
}

TEST(BoundedQueue, CloseWakesWaitersAndRefusesPushesButKeepsQueuedItems) {
  BoundedQueue<int> q(4);
  std::thread waiter([&] { EXPECT_FALSE(q.pop(10s).has_value()); });
  std::this_thread::sleep_for(20ms);
  q.close();
  waiter.join();
  EXPECT_FALSE(q.push(1));

  BoundedQueue<int> r(4);
  EXPECT_TRUE(r.push(7));
  r.close();
  EXPECT_EQ(*r.pop(0ms), 7);
  EXPECT_FALSE(r.pop(0ms).has_value());
}

// As the pipeline uses it: producers never have more than capacity() items outstanding,
// so nothing is ever refused and every item arrives.
TEST(BoundedQueue, ProducersBoundedByCapacityLoseNothing) {
  constexpr int kCapacity = 8;
  BoundedQueue<int> q(kCapacity);
  std::atomic<int> outstanding{0}, consumed{0}, refused{0};
  std::atomic<bool> closed{false};
  std::vector<std::thread> threads;
  for (int c = 0; c < 2; ++c)
    threads.emplace_back([&] {
      for (;;) {
        if (q.pop(50ms)) {
          ++consumed;
          --outstanding;
        } else if (closed) {
          break;
        }
      }
    });
  for (int p = 0; p < 3; ++p)
    threads.emplace_back([&] {
      for (int i = 0; i < 5000; ++i) {
        // Take a slot first, as the pipeline does before it admits a frame.
        for (int n = outstanding.load(); n >= kCapacity || !outstanding.compare_exchange_weak(n, n + 1);
             n = outstanding.load())
          std::this_thread::yield();
        if (!q.push(i))
          ++refused;
      }
    });
  for (std::size_t i = 2; i < threads.size(); ++i)
    threads[i].join();
  while (q.size() > 0)
    std::this_thread::sleep_for(1ms);
  q.close();
  closed = true;
  threads[0].join();
  threads[1].join();
  EXPECT_EQ(refused.load(), 0);
  EXPECT_EQ(consumed.load(), 15000);
}

} // namespace
} // namespace polar

// The worker pool (core/thread_pool.h) that the pipeline and PFADN's tiles run on: every
// item once, worker indices in range, batches overlapping, completion strictly in
// submission order.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <random>
#include <set>

#include "core/thread_pool.h"

namespace {

using namespace polar;
using namespace std::chrono_literals;

TEST(ThreadPool, RunsEveryItemOnceOnAValidWorker) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.size(), 3);
  std::vector<std::atomic<int>> hits(1000);
  std::atomic<bool> bad_worker{false};
  pool.run(hits.size(), [&](int worker, std::size_t i) {
    if (worker < 0 || worker >= 3)
      bad_worker = true;
    ++hits[i];
  });
  for (auto &h : hits)
    ASSERT_EQ(h.load(), 1);
  EXPECT_FALSE(bad_worker.load());
}

TEST(ThreadPool, DefaultsToOneWorkerPerCore) {
  ThreadPool pool;
  EXPECT_EQ(pool.size(), ThreadPool::default_thread_count());
  EXPECT_GE(pool.size(), 1);
}

TEST(ThreadPool, DeliversBatchesInSubmissionOrderHoweverTheyFinish) {
  ThreadPool pool(4);
  std::mt19937 rng(42);
  std::mutex m;
  std::vector<int> delivered;
  constexpr int kBatches = 40;
  for (int b = 0; b < kBatches; ++b) {
    // Early batches are slow, later ones fast: without ordering they would overtake.
    const int sleep_us = (b % 5 == 0) ? 3000 : int(rng() % 200);
    const std::size_t items = std::size_t(b % 7); // includes empty batches
    pool.submit(
        items, [sleep_us](int, std::size_t) { std::this_thread::sleep_for(std::chrono::microseconds(sleep_us)); },
        [&, b] {
          std::lock_guard lock(m);
          delivered.push_back(b);
        });
  }
  pool.wait_idle();
  ASSERT_EQ(delivered.size(), std::size_t(kBatches));
  for (int b = 0; b < kBatches; ++b)
    EXPECT_EQ(delivered[std::size_t(b)], b);
}

TEST(ThreadPool, SuccessiveBatchesOverlap) {
  // Batch 0's first item waits until an item of batch 1 has run: that only completes if
  // idle workers pick up the next frame while the previous one is still running.
  ThreadPool pool(2);
  std::mutex m;
  std::condition_variable cv;
  bool second_started = false;
  bool overlapped = false;
  pool.submit(2, [&](int, std::size_t i) {
    if (i != 0)
      return;
    std::unique_lock lock(m);
    overlapped = cv.wait_for(lock, 10s, [&] { return second_started; });
  });
  pool.submit(1, [&](int, std::size_t) {
    std::lock_guard lock(m);
    second_started = true;
    cv.notify_all();
  });
  pool.wait_idle();
  EXPECT_TRUE(overlapped);
}

TEST(ThreadPool, ManyFramesInFlightFromSeveralProducers) {
  ThreadPool pool(3);
  std::mutex m;
  std::vector<int> delivered;
  std::atomic<int> items{0};
  std::vector<std::thread> producers;
  std::mutex submit_order;
  int next = 0;
  for (int p = 0; p < 3; ++p)
    producers.emplace_back([&] {
      for (int k = 0; k < 20; ++k) {
        std::lock_guard s(submit_order); // tickets follow submission order
        const int ticket = next++;
        pool.submit(
            5, [&](int, std::size_t) { ++items; },
            [&, ticket] {
              std::lock_guard lock(m);
              delivered.push_back(ticket);
            });
      }
    });
  for (auto &t : producers)
    t.join();
  pool.wait_idle();
  EXPECT_EQ(items.load(), 3 * 20 * 5);
  ASSERT_EQ(delivered.size(), 60u);
  for (int i = 0; i < 60; ++i)
    EXPECT_EQ(delivered[std::size_t(i)], i);
}

TEST(ThreadPool, RunBlocksUntilItsBatchIsDeliveredAndCallbacksMaySubmit) {
  ThreadPool pool(2);
  std::atomic<int> chained{0};
  pool.submit(3, [](int, std::size_t) {}, [&] {
    pool.submit(2, [&](int, std::size_t) { ++chained; }); // a callback may queue more work
  });
  std::atomic<int> n{0};
  pool.run(10, [&](int, std::size_t) { ++n; });
  EXPECT_EQ(n.load(), 10);
  pool.wait_idle();
  EXPECT_EQ(chained.load(), 2);
}

TEST(ThreadPool, DestructorFinishesQueuedWork) {
  std::atomic<int> n{0};
  std::atomic<int> done{0};
  {
    ThreadPool pool(2);
    for (int b = 0; b < 5; ++b)
      pool.submit(
          4, [&](int, std::size_t) {
            std::this_thread::sleep_for(1ms);
            ++n;
          },
          [&] { ++done; });
  }
  EXPECT_EQ(n.load(), 20);
  EXPECT_EQ(done.load(), 5);
}

} // namespace

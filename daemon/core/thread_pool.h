#pragma once
// A fixed set of worker threads shared by every frame. Work arrives as batches (one
// batch = the tiles of one frame): body(worker, i) runs once for each i in [0, count) on
// some worker, and `worker` (in [0, size())) lets the body use per-worker scratch memory
// without locks. Batches are started in submission order, so the tiles of frame n+1
// fill the workers as soon as frame n has no tile left to start (successive frames
// overlap), and each batch's completion callback runs in submission order, after
// every item of its batch and after the callbacks of all earlier batches: frames are
// delivered in order however their tiles finished.
//
// Bodies and callbacks must not throw and must not wait for other batches of the same
// pool (a worker that waits could be the one that would have run them).
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace polar {

class ThreadPool {
public:
  using Body = std::function<void(int worker, std::size_t index)>;
  using Done = std::function<void()>;

  // threads <= 0: default_thread_count().
  explicit ThreadPool(int threads = 0);
  // Finishes every submitted batch (and its callback), then joins the workers.
  ~ThreadPool();
  ThreadPool(const ThreadPool &) = delete;
  ThreadPool &operator=(const ThreadPool &) = delete;

  int size() const { return int(workers_.size()); }
  // std::thread::hardware_concurrency(), at least 1.
  static int default_thread_count();

  // Queues a batch and returns at once. `done` (may be empty) runs on a worker, or on
  // the calling thread for an empty batch whose predecessors are all delivered.
  void submit(std::size_t count, Body body, Done done = {});
  // Queues a batch and blocks until it is delivered. Not to be called from a worker.
  void run(std::size_t count, Body body);
  // Blocks until every batch submitted so far has been delivered.
  void wait_idle();

private:
  struct Batch {
    std::size_t count = 0;
    std::size_t next = 0;     // next index to hand out
    std::size_t finished = 0; // items done
    Body body;
    Done done;
  };

  void worker_loop(int worker);
  // Runs the callbacks of finished batches at the head of the delivery queue. Called
  // with the lock held; releases it around each callback.
  void deliver(std::unique_lock<std::mutex> &lock);

  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable delivered_;
  std::deque<std::shared_ptr<Batch>> to_start_;  // batches with items not yet handed out
  std::deque<std::shared_ptr<Batch>> to_deliver_; // every undelivered batch, in order
  bool delivering_ = false;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

} // namespace polar

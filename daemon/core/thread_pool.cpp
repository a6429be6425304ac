#include "core/thread_pool.h"

namespace polar {

int ThreadPool::default_thread_count() {
  const unsigned n = std::thread::hardware_concurrency();
  return n ? int(n) : 1;
}

ThreadPool::ThreadPool(int threads) {
  const int n = threads > 0 ? threads : default_thread_count();
  workers_.reserve(std::size_t(n));
  for (int i = 0; i < n; ++i)
    workers_.emplace_back([this, i] { worker_loop(i); });
}

ThreadPool::~ThreadPool() {
  wait_idle();
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (auto &t : workers_)
    t.join();
}

void ThreadPool::submit(std::size_t count, Body body, Done done) {
  auto batch = std::make_shared<Batch>();
  batch->count = count;
  batch->body = std::move(body);
  batch->done = std::move(done);
  std::unique_lock lock(mutex_);
  to_deliver_.push_back(batch);
  if (count == 0) {
    deliver(lock);
    return;
  }
  to_start_.push_back(std::move(batch));
  lock.unlock();
  if (count == 1)
    work_ready_.notify_one();
  else
    work_ready_.notify_all();
}

void ThreadPool::run(std::size_t count, Body body) {
  std::mutex m;
  std::condition_variable cv;
  bool finished = false;
  submit(count, std::move(body), [&] {
    std::lock_guard lock(m);
    finished = true;
    cv.notify_all();
  });
  std::unique_lock lock(m);
  cv.wait(lock, [&] { return finished; });
}

void ThreadPool::wait_idle() {
  std::unique_lock lock(mutex_);
  delivered_.wait(lock, [&] { return to_deliver_.empty() && !delivering_; });
}

void ThreadPool::worker_loop(int worker) {
  std::unique_lock lock(mutex_);
  for (;;) {
    work_ready_.wait(lock, [&] { return stopping_ || !to_start_.empty(); });
    if (to_start_.empty())
      return; // stopping, and nothing left to start
    std::shared_ptr<Batch> batch = to_start_.front();
    const std::size_t index = batch->next++;
    if (batch->next == batch->count)
      to_start_.pop_front();
    lock.unlock();
    batch->body(worker, index);
    lock.lock();
    if (++batch->finished == batch->count)
      deliver(lock);
  }
}

void ThreadPool::deliver(std::unique_lock<std::mutex> &lock) {
  if (delivering_)
    return; // the thread that is delivering re-checks the head after each callback
  delivering_ = true;
  while (!to_deliver_.empty() && to_deliver_.front()->finished == to_deliver_.front()->count) {
    std::shared_ptr<Batch> batch = std::move(to_deliver_.front());
    to_deliver_.pop_front();
    lock.unlock();
    if (batch->done)
      batch->done();
    batch.reset(); // release the body's captures outside the lock too
    lock.lock();
  }
  delivering_ = false;
  delivered_.notify_all();
}

} // namespace polar

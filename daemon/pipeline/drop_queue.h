#pragma once
// A bounded multi-producer/multi-consumer queue that never blocks its producer: when
// full it drops either the oldest queued item (keep the stream live) or the new one
// (keep what is queued), and counts every drop. This is how the pipeline stays bounded
// when processing is slower than the camera.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace polar {

enum class OverflowPolicy { DropOldest, DropNewest };

template <typename T> class DropQueue {
public:
  DropQueue(std::size_t capacity, OverflowPolicy policy) : capacity_(capacity ? capacity : 1), policy_(policy) {}

  // Never blocks. Returns false if `item` itself was dropped (DropNewest on a full queue
  // or a closed queue); with DropOldest the evicted item is destroyed outside the lock.
  bool push(T item) {
    std::optional<T> evicted;
    {
      std::lock_guard lock(mutex_);
      if (closed_)
        return false;
      if (items_.size() >= capacity_) {
        ++dropped_;
        if (policy_ == OverflowPolicy::DropNewest)
          return false;
        evicted.emplace(std::move(items_.front()));
        items_.pop_front();
      }
      items_.push_back(std::move(item));
      ++pushed_;
    }
    ready_.notify_one();
    return true;
  }

  // Waits up to `timeout` for an item; nullopt on timeout or when closed and empty.
  template <typename Rep, typename Period> std::optional<T> pop(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [&] { return !items_.empty() || closed_; }) || items_.empty())
      return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  // Wakes every waiter; later pushes are refused, queued items can still be popped.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  void clear() {
    std::deque<T> old;
    {
      std::lock_guard lock(mutex_);
      old.swap(items_);
    }
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }
  std::size_t capacity() const { return capacity_; }
  std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }
  std::uint64_t pushed() const {
    std::lock_guard lock(mutex_);
    return pushed_;
  }

private:
  const std::size_t capacity_;
  const OverflowPolicy policy_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
  std::uint64_t dropped_ = 0;
  std::uint64_t pushed_ = 0;
  bool closed_ = false;
};

} // namespace polar

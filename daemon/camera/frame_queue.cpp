#include "camera/frame_queue.h"

#include <algorithm>
#include <utility>

namespace polar::camera {

FrameQueue::FrameQueue(int capacity, DropPolicy policy)
    : capacity_(std::max(capacity, 1)), policy_(policy), ring_(std::size_t(capacity_)) {}

bool FrameQueue::push(RawFrame &frame) {
  tap_.deliver(frame); // on the producer's thread, outside the queue's lock
  {
    std::lock_guard lock(mutex_);
    if (count_ == capacity_) {
      ++dropped_;
      if (policy_ == DropPolicy::DropNewest)
        return false; // `frame` stays with the producer as storage for the next one
      // DropOldest: the new frame takes the oldest one's slot, whose storage goes back to
      // the producer.
      std::swap(ring_[std::size_t(head_)], frame);
      head_ = (head_ + 1) % capacity_;
      ready_.notify_one();
      return false;
    }
    std::swap(ring_[std::size_t((head_ + count_) % capacity_)], frame);
    ++count_; // `frame` now holds the free slot's old storage (empty only during warm-up)
  }
  ready_.notify_one();
  return true;
}

bool FrameQueue::pop(RawFrame &out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return count_ > 0 || closed_; }) || count_ == 0)
    return false;
  // The consumer's old frame goes into the emptied slot, so its storage is reused by a
  // later push(); the consumer never makes the queue hold more than capacity frames.
  std::swap(ring_[std::size_t(head_)], out);
  head_ = (head_ + 1) % capacity_;
  --count_;
  return true;
}

bool FrameQueue::pop_latest(RawFrame &out, std::chrono::milliseconds timeout, std::uint64_t &skipped) {
  skipped = 0;
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return count_ > 0 || closed_; }) || count_ == 0)
    return false;
  skipped = std::uint64_t(count_ - 1);
  const int newest = (head_ + count_ - 1) % capacity_;
  std::swap(ring_[std::size_t(newest)], out);
  // Every slot is free again; the next push() starts at the slot just emptied.
  head_ = newest;
  count_ = 0;
  return true;
}

void FrameQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  ready_.notify_all();
}

void FrameQueue::clear() {
  std::lock_guard lock(mutex_);
  head_ = 0;
  count_ = 0; // the slots keep their storage for later pushes
}

int FrameQueue::size() const {
  std::lock_guard lock(mutex_);
  return count_;
}

std::uint64_t FrameQueue::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

} // namespace polar::camera

#include "camera/frame_tap.h"

#include <utility>

namespace polar::camera {

void FrameTap::set(Callback callback) {
  std::lock_guard lock(mutex_);
  callback_ = std::move(callback);
  active_.store(bool(callback_), std::memory_order_release);
}

void FrameTap::clear() {
  Callback old;
  {
    std::lock_guard lock(mutex_);
    old = std::move(callback_);
    callback_ = nullptr;
    active_.store(false, std::memory_order_release);
  }
  // `old` (and what it holds) goes here, outside the lock.
}

void FrameTap::deliver(const RawFrame &frame) {
  if (!active())
    return;
  std::lock_guard lock(mutex_);
  if (callback_)
    callback_(frame);
}

} // namespace polar::camera

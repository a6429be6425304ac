#include "control/reply_mailbox.h"

#include <utility>

namespace polar::control {

void ReplyMailbox::post(Outcome outcome) {
  {
    std::lock_guard lock(mutex_);
    if (closed())
      return;
    queue_.push_back(std::move(outcome));
  }
  event_.signal();
}

std::deque<Outcome> ReplyMailbox::take() {
  event_.drain();
  std::lock_guard lock(mutex_);
  return std::exchange(queue_, {});
}

void ReplyMailbox::close() {
  {
    std::lock_guard lock(mutex_);
    closed_.store(true, std::memory_order_release);
    queue_.clear();
  }
  event_.signal();
}

} // namespace polar::control

#include "control/event_fd.h"

#include <sys/eventfd.h>
#include <unistd.h>

namespace polar::control {

EventFd::EventFd() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

EventFd::~EventFd() {
  if (fd_ >= 0)
    ::close(fd_);
}

void EventFd::signal() const {
  const std::uint64_t one = 1;
  // Only fails when the counter is saturated, and then the poller is awake anyway.
  [[maybe_unused]] ssize_t n = ::write(fd_, &one, sizeof one);
}

void EventFd::drain() const {
  std::uint64_t value = 0;
  [[maybe_unused]] ssize_t n = ::read(fd_, &value, sizeof value);
}

} // namespace polar::control

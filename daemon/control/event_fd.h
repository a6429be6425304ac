#pragma once
// A non-blocking eventfd that wakes one poller: other threads signal it, the thread that
// polls fd() drains it. Owns the descriptor (closed on destruction).
#include <cstdint>

namespace polar::control {

class EventFd {
public:
  EventFd();
  ~EventFd();
  EventFd(const EventFd &) = delete;
  EventFd &operator=(const EventFd &) = delete;

  bool valid() const { return fd_ >= 0; } // false when eventfd() failed (errno says why)
  int fd() const { return fd_; }
  void signal() const;
  void drain() const;

private:
  int fd_;
};

} // namespace polar::control

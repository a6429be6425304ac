#include "camera/reconnect_backoff.h"

#include <algorithm>

namespace polar::camera {

ReconnectBackoff::ReconnectBackoff(Seconds initial, Seconds max, double factor)
    : initial_(std::max(initial, Seconds(0.001))), max_(std::max(max, initial_)), factor_(std::max(factor, 1.0)),
      current_(initial_) {}

ReconnectBackoff::Seconds ReconnectBackoff::next() {
  const Seconds delay = std::min(current_, max_);
  current_ = std::min(Seconds(current_.count() * factor_), max_);
  ++attempts_;
  return delay;
}

} // namespace polar::camera

#pragma once
// At most `per_second` events a second, with a quarter interval of slack so that a frame
// arriving a little early (camera jitter) is not skipped: each taken event moves the next
// allowed time one interval on from the later of then and now, so no credit is banked while
// idle and the long-run rate never exceeds per_second. Used by the view tap (pictures
// overall) and the viewer pacer (pictures per viewer).
#include <algorithm>
#include <chrono>

namespace polar::web {

class RateGate {
public:
  using Clock = std::chrono::steady_clock;
  explicit RateGate(double per_second)
      : interval_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / per_second))) {}

  bool ready(Clock::time_point now) const { return !started_ || now >= next_ - interval_ / 4; }
  void take(Clock::time_point now) {
    next_ = (started_ ? std::max(next_, now) : now) + interval_;
    started_ = true;
  }
  Clock::duration interval() const { return interval_; }

private:
  Clock::duration interval_;
  Clock::time_point next_{};
  bool started_ = false;
};

} // namespace polar::web

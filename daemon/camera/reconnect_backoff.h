#pragma once
// Delays between reconnection attempts: initial, initial*factor, ... capped at `max`.
// The cap keeps a daemon retrying forever without busy-looping, and a camera that comes
// back is found at most `max` seconds late.
#include <chrono>

namespace polar::camera {

class ReconnectBackoff {
public:
  using Seconds = std::chrono::duration<double>;

  // initial and max are clamped to at least 1 ms; max to at least initial; factor to >= 1.
  ReconnectBackoff(Seconds initial, Seconds max, double factor = 2.0);

  // The delay before the next attempt; each call advances the schedule.
  Seconds next();
  // Back to the initial delay (after the camera streams again).
  void reset() {
    attempts_ = 0;
    current_ = initial_;
  }
  // Attempts scheduled since the last reset.
  int attempts() const { return attempts_; }
  // True once next() keeps returning max (further failures are no longer news).
  bool at_cap() const { return current_ >= max_; }
  Seconds max() const { return max_; }

private:
  Seconds initial_, max_;
  double factor_;
  Seconds current_;
  int attempts_ = 0;
};

} // namespace polar::camera

#pragma once
// When one live-view viewer gets its next picture (web/live_view.cpp; docs/web.md): only
// after it took the previous one (every byte of that part written to its socket) and at
// most max_fps (web/rate_gate.h). Pictures that arrive meanwhile are not queued: the newest
// replaces the one held, so a viewer holds at most one picture besides the one in writing
// whatever its speed (and pictures are shared by all viewers), and a newer picture that
// replaces an unsent one is a skip. A viewer with a part unwritten for
// stall_timeout is stalled (the live view disconnects it). Pure logic, no I/O: the caller
// says what happened and when.
#include <chrono>

#include "web/rate_gate.h"

namespace polar::web {

class ViewerPacer {
public:
  using Clock = std::chrono::steady_clock;

  // max_fps > 0; stall_timeout > 0.
  ViewerPacer(double max_fps, Clock::duration stall_timeout);

  enum class Offer {
    Send,     // send this picture now (call sent())
    Held,     // keep it; it goes when due() says so
    Replaced, // keep it instead of the one held before, which is skipped
  };
  // A new picture is ready for this viewer.
  Offer offer(Clock::time_point now);
  // The caller started writing the held (or just offered) picture.
  void sent(Clock::time_point now);
  // The part being written was taken entirely.
  void taken();
  // Whether a held picture may be sent now (nothing in writing, the interval passed).
  bool due(Clock::time_point now) const;
  // A part has been in writing for longer than stall_timeout.
  bool stalled(Clock::time_point now) const;

  bool writing() const { return writing_; }
  bool holding() const { return holding_; }

private:
  RateGate rate_;
  Clock::duration stall_timeout_;
  bool writing_ = false, holding_ = false;
  Clock::time_point sent_at_{};
};

} // namespace polar::web

#pragma once
// A simulated hardware trigger line: the process's SIGUSR1 is a rising edge and SIGUSR2 a
// falling edge on the line --trigger-line names (kill -USR1 <pid> from a test).
//
// The handlers (sigaction) only do async-signal-safe work: read CLOCK_REALTIME (the edge's
// time, so that the delay to the thread that acts on it does not shift the exposure),
// bump an atomic edge count and write to an eventfd that wakes that thread. One instance
// per process (the signals are the process's); the previous handlers come back with it.
#include <cstdint>
#include <memory>
#include <vector>

#include "core/status.h"

namespace polar::fake_camera {

enum class Edge { Rising, Falling };

struct LineEdge {
  Edge edge = Edge::Rising;
  std::int64_t host_ns = 0; // CLOCK_REALTIME when the signal was handled
};

class TriggerLineSignals {
public:
  // Error when another instance holds the signals or the eventfd cannot be made.
  static Result<std::unique_ptr<TriggerLineSignals>> install();
  ~TriggerLineSignals();
  TriggerLineSignals(const TriggerLineSignals &) = delete;
  TriggerLineSignals &operator=(const TriggerLineSignals &) = delete;

  int wake_fd() const { return fd_; } // readable after an edge
  // The edges since the last call, in time order. Edges of one kind that came faster than
  // the caller took them share the time of the last one (only one can start a frame).
  std::vector<LineEdge> take();

private:
  explicit TriggerLineSignals(int fd) : fd_(fd) {}
  int fd_ = -1;
  std::uint64_t seen_rising_ = 0, seen_falling_ = 0;
};

} // namespace polar::fake_camera

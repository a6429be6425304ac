#pragma once
// SIGINT/SIGTERM as a request to stop, for commands that run until Ctrl-C (monitor,
// record): the handler only sets a flag, the loop notices it, finishes cleanly and exits 0.
// Blocking calls (ZeroMQ receives) are interrupted, not restarted, so the loop notices at once.
#include <chrono>
#include <csignal>

namespace polarctl {

class StopSignal {
public:
  StopSignal();  // installs the handlers
  ~StopSignal(); // restores the previous ones
  StopSignal(const StopSignal &) = delete;
  StopSignal &operator=(const StopSignal &) = delete;

  bool requested() const;
  // Sleeps until `deadline` or a stop request; true if a stop was requested.
  bool sleep_until(std::chrono::steady_clock::time_point deadline) const;

private:
  struct sigaction old_int_{}, old_term_{};
};

} // namespace polarctl

#include "stop_signal.h"

#include <algorithm>
#include <thread>

namespace polarctl {
namespace {

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop_signal(int) { g_stop = 1; }

} // namespace

StopSignal::StopSignal() {
  g_stop = 0;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0; // no SA_RESTART: a blocked receive returns EINTR
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}

StopSignal::~StopSignal() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

bool StopSignal::requested() const { return g_stop != 0; }

bool StopSignal::sleep_until(std::chrono::steady_clock::time_point deadline) const {
  // Short slices: a signal may land between the check and the sleep.
  constexpr auto kSlice = std::chrono::milliseconds(20);
  while (!requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline)
      return false;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(kSlice, deadline - now));
  }
  return true;
}

} // namespace polarctl

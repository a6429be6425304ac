#include "trigger_line.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <sys/eventfd.h>
#include <unistd.h>

namespace polar::fake_camera {
namespace {

// What the handlers touch: lock-free atomics only (async-signal-safe).
std::atomic<int> g_wake_fd{-1};
std::atomic<std::uint64_t> g_rising{0}, g_falling{0};
std::atomic<std::int64_t> g_rising_ns{0}, g_falling_ns{0};
struct sigaction g_previous_usr1, g_previous_usr2;
static_assert(std::atomic<std::uint64_t>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

void on_edge(int signal) {
  const int saved_errno = errno;
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  const std::int64_t ns = std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  // The time first, then the count: whoever sees the count sees this edge's time (or a later one).
  if (signal == SIGUSR1) {
    g_rising_ns.store(ns, std::memory_order_relaxed);
    g_rising.fetch_add(1, std::memory_order_release);
  } else {
    g_falling_ns.store(ns, std::memory_order_relaxed);
    g_falling.fetch_add(1, std::memory_order_release);
  }
  if (const int fd = g_wake_fd.load(std::memory_order_relaxed); fd >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(fd, &one, sizeof one);
  }
  errno = saved_errno;
}

} // namespace

Result<std::unique_ptr<TriggerLineSignals>> TriggerLineSignals::install() {
  const int fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (fd < 0)
    return Status::error(std::string("cannot create the trigger line's eventfd: ") + std::strerror(errno));
  int expected = -1;
  if (!g_wake_fd.compare_exchange_strong(expected, fd)) {
    ::close(fd);
    return Status::error("the trigger line signals (SIGUSR1/SIGUSR2) are already taken by another fake camera "
                         "in this process");
  }
  std::unique_ptr<TriggerLineSignals> self(new TriggerLineSignals(fd));
  self->seen_rising_ = g_rising.load();
  self->seen_falling_ = g_falling.load();
  struct sigaction action {};
  action.sa_handler = on_edge;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART; // the camera's other threads' system calls go on
  ::sigaction(SIGUSR1, &action, &g_previous_usr1);
  ::sigaction(SIGUSR2, &action, &g_previous_usr2);
  return self;
}

TriggerLineSignals::~TriggerLineSignals() {
  ::sigaction(SIGUSR1, &g_previous_usr1, nullptr);
  ::sigaction(SIGUSR2, &g_previous_usr2, nullptr);
  g_wake_fd.store(-1);
  ::close(fd_);
}

std::vector<LineEdge> TriggerLineSignals::take() {
  std::uint64_t drained = 0;
  [[maybe_unused]] const ssize_t n = ::read(fd_, &drained, sizeof drained); // EAGAIN when no edge came
  std::vector<LineEdge> edges;
  const std::uint64_t rising = g_rising.load(std::memory_order_acquire);
  const std::uint64_t falling = g_falling.load(std::memory_order_acquire);
  for (; seen_rising_ < rising; ++seen_rising_)
    edges.push_back({Edge::Rising, g_rising_ns.load(std::memory_order_relaxed)});
  for (; seen_falling_ < falling; ++seen_falling_)
    edges.push_back({Edge::Falling, g_falling_ns.load(std::memory_order_relaxed)});
  std::stable_sort(edges.begin(), edges.end(),
                   [](const LineEdge &a, const LineEdge &b) { return a.host_ns < b.host_ns; });
  return edges;
}

} // namespace polar::fake_camera

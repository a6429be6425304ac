#pragma once
// sd_notify(3) for Type=notify: READY=1 once the sockets are bound, STATUS= with the
// camera state, WATCHDOG=1 while the pipeline is healthy, STOPPING=1 on shutdown.
// Outside systemd (no NOTIFY_SOCKET) every call is a cheap no-op.
#include <chrono>
#include <optional>
#include <string>

namespace polar {

class SystemdNotifier {
public:
  SystemdNotifier();

  bool active() const { return active_; }
  // The watchdog interval systemd asked for (WatchdogSec=), if any; ping at half of it.
  std::optional<std::chrono::microseconds> watchdog_interval() const { return watchdog_; }

  void ready(const std::string &status);
  void status(const std::string &status);
  void watchdog();
  void stopping();

private:
  void notify(const std::string &state);
  bool active_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
  std::string last_status_;
};

} // namespace polar

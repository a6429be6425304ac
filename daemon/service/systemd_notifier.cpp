#include "service/systemd_notifier.h"

#include <cstdlib>
#include <systemd/sd-daemon.h>

namespace polar {

SystemdNotifier::SystemdNotifier() {
  active_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  if (active_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0)
    watchdog_ = std::chrono::microseconds(usec);
}

void SystemdNotifier::notify(const std::string &state) {
  if (active_)
    sd_notify(0, state.c_str());
}

void SystemdNotifier::ready(const std::string &status) {
  last_status_ = status;
  notify("READY=1\nSTATUS=" + status);
}

void SystemdNotifier::status(const std::string &status) {
  if (status == last_status_)
    return;
  last_status_ = status;
  notify("STATUS=" + status);
}

void SystemdNotifier::watchdog() { notify("WATCHDOG=1"); }
void SystemdNotifier::stopping() { notify("STOPPING=1"); }

} // namespace polar

#include "security/denial_log.h"

namespace polar::security {

DenialLog::DenialLog(Clock::duration window, std::size_t max_keys) : window_(window), max_keys_(max_keys) {}

void DenialLog::forget_quiet_keys(Clock::time_point now) {
  // A key logged more than a window ago with nothing suppressed since has nothing to report.
  std::erase_if(entries_, [&](const auto &item) {
    return now - item.second.last_logged >= window_ && item.second.suppressed == 0;
  });
}

std::optional<std::uint64_t> DenialLog::note(const std::string &key, Clock::time_point now) {
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    if (entries_.size() >= max_keys_)
      forget_quiet_keys(now);
    const std::string &slot = entries_.size() >= max_keys_ ? std::string(kOtherKeys) : key;
    it = entries_.find(slot);
    if (it == entries_.end()) {
      entries_.emplace(slot, Entry{now, 0});
      return 0;
    }
  }
  Entry &entry = it->second;
  if (now - entry.last_logged < window_) {
    ++entry.suppressed;
    return std::nullopt;
  }
  const std::uint64_t suppressed = entry.suppressed;
  entry = Entry{now, 0};
  return suppressed;
}

} // namespace polar::security

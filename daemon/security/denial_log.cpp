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
  if (auto it = entries_.find(key); it != entries_.end())
    return note_entry(it->second, now);
  if (entries_.size() >= max_keys_)
    forget_quiet_keys(now);
  if (entries_.size() < max_keys_) {
    entries_.emplace(key, Entry{now, 0});
    return 0;
  }
  if (!other_keys_) {
    other_keys_ = Entry{now, 0};
    return 0;
  }
  return note_entry(*other_keys_, now);
}

std::optional<std::uint64_t> DenialLog::note_entry(Entry &entry, Clock::time_point now) {
  if (now - entry.last_logged < window_) {
    ++entry.suppressed;
    return std::nullopt;
  }
  const std::uint64_t suppressed = entry.suppressed;
  entry = Entry{now, 0};
  return suppressed;
}

} // namespace polar::security

#pragma once
// Rate limit for denial log lines: a refused key is logged at most once per window (a
// minute), the next line saying how many refusals of that key were not logged. A client
// retrying a refused handshake every 100 ms would otherwise write 600 lines a minute.
//
// Bounded: at most max_keys keys are tracked; keys not refused for a window are forgotten
// first, and while the table is full a new key shares one "other keys" entry, so a flood of
// random keys writes at most about max_keys + 1 lines per window.
//
// Not thread-safe: its owner (ZapAuthenticator) calls it under its own mutex.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>

namespace polar::security {

class DenialLog {
public:
  using Clock = std::chrono::steady_clock;
  explicit DenialLog(Clock::duration window = std::chrono::minutes(1), std::size_t max_keys = 256);

  // A refusal of `key` at `now`: the number of refusals of that key not logged since its
  // last line when a line is due now (0 for the first), nullopt when this one is not logged.
  std::optional<std::uint64_t> note(const std::string &key, Clock::time_point now);
  // Keys with an entry of their own, plus one for the shared entry once it is used.
  std::size_t tracked_keys() const { return entries_.size() + (other_keys_ ? 1 : 0); }

private:
  struct Entry {
    Clock::time_point last_logged;
    std::uint64_t suppressed = 0;
  };
  void forget_quiet_keys(Clock::time_point now);
  std::optional<std::uint64_t> note_entry(Entry &entry, Clock::time_point now);

  Clock::duration window_;
  std::size_t max_keys_;
  std::unordered_map<std::string, Entry> entries_;
  std::optional<Entry> other_keys_; // shared by new keys while entries_ is full
};

} // namespace polar::security

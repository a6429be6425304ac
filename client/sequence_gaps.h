#pragma once
// Gap detection from FrameHeader sequence numbers (proto/README.md §3): per topic,
// sequence must be the previous + 1 while publisher_start_ns stays the same.
#include <cstdint>
#include <optional>
#include <string>

#include "polar/v1/frame.pb.h"

namespace polarctl {

struct SequenceEvent {
  enum class Kind { Lost, Restarted, Backwards } kind;
  std::uint64_t after_sequence = 0; // last sequence seen before the event
  std::uint64_t sequence = 0;       // the message that revealed it
  std::uint64_t missing = 0;        // Lost: messages lost in between
  std::string text() const;
};

class SequenceTracker {
public:
  // Nothing for the first message or an in-order one.
  std::optional<SequenceEvent> check(const polar::v1::FrameHeader &header);
  std::uint64_t lost() const { return lost_; }

private:
  std::optional<std::uint64_t> last_start_, last_sequence_;
  std::uint64_t lost_ = 0;
};

} // namespace polarctl

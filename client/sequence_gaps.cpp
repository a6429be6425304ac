#include "sequence_gaps.h"

namespace polarctl {

std::string SequenceEvent::text() const {
  switch (kind) {
  case Kind::Lost:
    return "gap: " + std::to_string(missing) + " message(s) lost between sequence " + std::to_string(after_sequence) +
           " and " + std::to_string(sequence);
  case Kind::Restarted:
    return "polard restarted (new publisher_start_ns): sequence " + std::to_string(sequence) + " after " +
           std::to_string(after_sequence);
  case Kind::Backwards:
    return "sequence went back from " + std::to_string(after_sequence) + " to " + std::to_string(sequence);
  }
  return {};
}

std::optional<SequenceEvent> SequenceTracker::check(const polar::v1::FrameHeader &h) {
  const auto start = last_start_;
  const auto last = last_sequence_;
  last_start_ = h.publisher_start_ns();
  last_sequence_ = h.sequence();
  if (!last)
    return std::nullopt;
  if (*start != h.publisher_start_ns())
    return SequenceEvent{SequenceEvent::Kind::Restarted, *last, h.sequence(), 0};
  if (h.sequence() == *last + 1)
    return std::nullopt;
  if (h.sequence() > *last + 1) {
    const std::uint64_t missing = h.sequence() - *last - 1;
    lost_ += missing;
    return SequenceEvent{SequenceEvent::Kind::Lost, *last, h.sequence(), missing};
  }
  return SequenceEvent{SequenceEvent::Kind::Backwards, *last, h.sequence(), 0};
}

} // namespace polarctl

#pragma once
// Wall-clock time as the wire carries it (host_timestamp_ns, state_since_ns,
// publisher start): nanoseconds since the Unix epoch, CLOCK_REALTIME. Durations and
// deadlines use std::chrono::steady_clock instead; this clock can jump.
#include <cstdint>

namespace polar {

std::uint64_t realtime_ns();

} // namespace polar

#pragma once
// Wall-clock time as the wire carries it (host_timestamp_ns, state_since_ns,
// publisher start): nanoseconds since the Unix epoch, CLOCK_REALTIME. Durations and
// deadlines use std::chrono::steady_clock instead; this clock can jump.
#include <chrono>
#include <cstdint>
#include <string>

namespace polar {

std::uint64_t realtime_ns();

// b - a in seconds (steady clock).
double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b);
// A duration for log lines: "2.50 s".
std::string seconds_text(double seconds);

} // namespace polar

#pragma once
// The times and names of a software trigger on polarctl's side: --at TIME (when polard fires
// it, as CLOCK_REALTIME ns: TriggerRequest.at_host_ns), the trigger's random id, and the UTC
// text the trigger line prints.
#include <cstdint>
#include <string>
#include <string_view>

#include "core/status.h"

namespace polarctl {

// polard fires at most this far ahead (control.proto TriggerRequest.at_host_ns).
inline constexpr double kMaxTriggerLeadSeconds = 10.0;

// --at TIME: "+SECONDS" after `now_ns` (decimal digits with an optional fraction, at most
// kMaxTriggerLeadSeconds: "+0.5", "+2"), or an absolute CLOCK_REALTIME ns count (digits only;
// "0" is "at once"). A count below 10^18 ns (before 2001) is refused as a likely mistake (seconds
// or milliseconds given for ns). Whether an absolute time lies too far ahead or behind is
// polard's to say: its clock decides, and it may be another host's. The error says what is
// accepted.
polar::Result<std::uint64_t> parse_trigger_time(std::string_view text, std::uint64_t now_ns);

// CLOCK_REALTIME now, ns since the Unix epoch (the clock of at_host_ns and every host time of
// a frame header).
std::uint64_t realtime_ns();

// A random, non-zero 64-bit trigger id (std::random_device).
std::uint64_t random_trigger_id();

// "2026-12-18T11:54:07.123456789Z" for CLOCK_REALTIME ns; "-" for 0 (not set).
std::string utc_text(std::uint64_t ns);

} // namespace polarctl

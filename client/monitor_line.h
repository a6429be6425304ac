#pragma once
// One line of `polarctl monitor` from a status reply: state, rates, drops by cause (with
// what is new since the previous line), latency, queue.
#include <string>

#include "polar/v1/control.pb.h"

namespace polarctl {

// `previous` may be null (first line). `clock` is the wall-clock time to start the line with.
std::string monitor_line(const polar::v1::StatusReply &now, const polar::v1::StatusReply *previous,
                         const std::string &clock);

// "HH:MM:SS" of the local time now.
std::string clock_text();

} // namespace polarctl

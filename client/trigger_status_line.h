#pragma once
// polarctl status' trigger line, from StatusReply.trigger ([camera] trigger, docs/timing.md).
#include <string>

#include "polar/v1/control.pb.h"

namespace polarctl {

// "trigger     software (Software), waiting, 12 sent, 11 answered, 1 missed, last frame 0.4 s ago"
// ("free" alone when free-running; "not waiting"; "no frame yet" for seconds_since_frame < 0).
// No newline.
std::string trigger_status_line(const polar::v1::TriggerStatus &trigger);

} // namespace polarctl

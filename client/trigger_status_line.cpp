#include "trigger_status_line.h"

#include <cstdio>

namespace polarctl {

std::string trigger_status_line(const polar::v1::TriggerStatus &t) {
  std::string line = "trigger     " + (t.mode().empty() ? std::string("?") : t.mode());
  if (!t.source().empty())
    line += " (" + t.source() + ")";
  if (t.mode() != "free")
    line += t.waiting() ? ", waiting" : ", not waiting";
  line += ", " + std::to_string(t.triggers_sent()) + " sent, " + std::to_string(t.triggers_answered()) +
          " answered, " + std::to_string(t.triggers_missed()) + " missed, ";
  if (t.seconds_since_frame() < 0) {
    line += "no frame yet";
  } else {
    char seconds[48];
    std::snprintf(seconds, sizeof seconds, "last frame %.1f s ago", t.seconds_since_frame());
    line += seconds;
  }
  return line;
}

} // namespace polarctl

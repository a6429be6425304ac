#include "security_lines.h"

namespace polarctl {

std::vector<std::string> security_lines(const polar::v1::SecurityStats &s) {
  std::vector<std::string> lines;
  if (s.mechanism().empty())
    return lines;
  if (s.mechanism() == "curve") {
    lines.push_back("security    curve, " + std::to_string(s.authorized_keys()) +
                    (s.authorized_keys() == 1 ? " authorised key" : " authorised keys") +
                    "; refused: " + std::to_string(s.subscribe_denied()) + " subscribe and " +
                    std::to_string(s.control_denied()) + " control handshakes, " +
                    std::to_string(s.requests_denied()) + " requests for their key's role");
  } else if (s.insecure_remote()) {
    lines.push_back("security    " + s.mechanism() +
                    ": WITHOUT authentication on an endpoint other machines can reach "
                    "([security] allow_insecure_remote = true)");
  } else {
    lines.push_back("security    " + s.mechanism() + " (no authentication; loopback or local endpoints only)");
  }
  for (const auto &sub : s.subscribers()) {
    std::string who = sub.key_name().empty() ? std::string("(key not known)") : sub.key_name();
    if (!sub.role().empty())
      who += " (" + sub.role() + ")";
    lines.push_back("subscriber  " + who + " from " + (sub.peer_address().empty() ? "?" : sub.peer_address()));
  }
  return lines;
}

} // namespace polarctl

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
                    std::to_string(s.handshakes_failed()) +
                    (s.handshakes_failed() == 1 ? " client without a key, " : " clients without a key, ") +
                    std::to_string(s.requests_denied()) + " requests for their key's role");
  } else if (s.insecure_remote()) {
    lines.push_back("security    " + s.mechanism() +
                    ": WITHOUT authentication on an endpoint other machines can reach "
                    "([security] allow_insecure_remote = true)");
  } else {
    lines.push_back("security    " + s.mechanism() + " (no authentication; loopback or local endpoints only)");
  }
  for (const auto &sub : s.subscribers()) {
    // Without CURVE nobody has a key; with it, a name is unknown when two keys connected from
    // one address at once (proto/README.md §5).
    std::string who = !sub.key_name().empty()      ? sub.key_name()
                      : s.mechanism() == "curve"   ? std::string("(key not known)")
                                                   : std::string("(no key)");
    if (!sub.role().empty())
      who += " (" + sub.role() + ")";
    lines.push_back("subscriber  " + who + " from " + (sub.peer_address().empty() ? "?" : sub.peer_address()));
  }
  return lines;
}

} // namespace polarctl

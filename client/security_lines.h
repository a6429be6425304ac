#pragma once
// The lines of `polarctl status` about authentication (StatusReply.security): the
// mechanism, the authorised keys, the refusals, and the connected subscribers by key name.
#include <string>
#include <vector>

#include "polar/v1/control.pb.h"

namespace polarctl {

// Each line starts with its 12-column label like the other status lines, no newline.
// Empty for a polard too old to report security (mechanism not set).
std::vector<std::string> security_lines(const polar::v1::SecurityStats &security);

} // namespace polarctl

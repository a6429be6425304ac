#pragma once
// Where polarctl subscribes to polard's stream: the publish endpoint polard reports in its
// status is as bound, which may be every interface rather than an address to connect to.
#include <string>

namespace polarctl {

// "tcp://HOST:PORT" -> "HOST" ("[::]" keeps its brackets); empty if not tcp or no port.
std::string tcp_host(const std::string &endpoint);

// A publish endpoint bound to every interface (0.0.0.0, *, ::, [::]) is reached at the
// host we already reach the control socket on; any other comes back unchanged, as does
// a wildcard when the control endpoint is not tcp.
std::string reachable_publish_endpoint(const std::string &publish, const std::string &control);

} // namespace polarctl

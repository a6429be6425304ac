#pragma once
// Why a ZeroMQ endpoint did not answer. ZeroMQ hides connection failures (it retries
// silently), so after a timeout we try one plain TCP connect to tell "nothing listens
// there" (polard not running, wrong port) from "polard is there but did not answer".
#include <string>

namespace polarctl {

enum class Reachability { Refused, Listening, Unknown };

// tcp://HOST:PORT only; anything else (ipc://, a name that does not resolve) is Unknown.
Reachability probe_endpoint(const std::string &endpoint);

// The message for a request to `endpoint` that got no answer within `timeout_ms`.
std::string no_answer_message(const std::string &endpoint, long timeout_ms);

} // namespace polarctl

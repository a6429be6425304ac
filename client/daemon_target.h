#pragma once
// Which polard a command talks to, the same way for every daemon command:
// --endpoint tcp://HOST:PORT, or --serial S [--config-dir D] (the [control] endpoint of
// D/S.conf, read with polard's own config loader), plus --timeout MS for each answer.
#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "control_client.h"
#include "option_parser.h"
#include "polar/v1/control.pb.h"

namespace polarctl {

struct DaemonTarget {
  std::string control_endpoint;
  std::chrono::milliseconds timeout{5000};
};

// Declares --endpoint, --serial, --config-dir and --timeout.
void add_target_options(OptionParser &parser);

// The target named by the parsed options. On a problem it prints a message naming the
// flag, and the usage, and returns nullopt; the caller exits 2 (usage error).
std::optional<DaemonTarget> parse_target(const OptionParser &parser);

// A request stamped with an id and this client's name, for the daemon's log.
polar::v1::Request new_request(std::string_view command);
// new_request() asking for polard's status.
polar::v1::Request status_request(std::string_view command);

// Prints polard's Error reply (code and its message, which names what is accepted); returns 1.
int report_refusal(const polar::v1::Reply &reply, std::string_view command);

// One exchange with the target, waiting `timeout` (default: the target's --timeout). The
// reply, or nullopt after printing why there is none ("polarctl COMMAND: ..."): no
// answer, or polard's refusal. The command then exits 1.
std::optional<ControlReply> ask_daemon(const DaemonTarget &target, const polar::v1::Request &request,
                                       std::string_view command,
                                       std::optional<std::chrono::milliseconds> timeout = std::nullopt);

} // namespace polarctl

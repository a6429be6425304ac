#pragma once
// Which polard a command talks to, the same way for every daemon command:
// --endpoint tcp://HOST:PORT, or --serial S [--config-dir D] (the [control] endpoint of
// D/S.conf, read with polard's own config loader), plus --timeout MS for each answer, and
// the CURVE keys when polard uses them: --server-key FILE --client-key FILE (defaults in
// key_file_choice.h; README, "Remote access").
#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "control_client.h"
#include "curve_client.h"
#include "option_parser.h"
#include "polar/v1/control.pb.h"

namespace polarctl {

struct DaemonTarget {
  std::string control_endpoint;
  std::chrono::milliseconds timeout{5000};
  std::optional<CurveClient> curve; // nullopt: the NULL mechanism
  std::string serial;                // as named by --serial; "" for --endpoint
  const CurveClient *curve_client() const { return curve ? &*curve : nullptr; }
};

// Declares --endpoint, --serial, --config-dir, --timeout, --server-key and --client-key.
void add_target_options(OptionParser &parser);

// The target named by the parsed options, its key files loaded. On a problem it prints a
// message naming the flag (or file), and the usage, and returns nullopt; the caller exits 2.
std::optional<DaemonTarget> parse_target(const OptionParser &parser);

// Every daemon the options name, in order: each --endpoint, then each --serial (several of
// either, for commands that talk to several daemons: snapshot --trigger). --timeout and the
// key options apply to each; --serial's config supplies its own server key as for one. On a
// problem, as parse_target(); an empty list is "say which daemon".
std::optional<std::vector<DaemonTarget>> parse_targets(const OptionParser &parser);

// A request stamped with an id and this client's name, for the daemon's log.
polar::v1::Request new_request(std::string_view command);
// new_request() asking for polard's status.
polar::v1::Request status_request(std::string_view command);

// The line for polard's Error reply: its code and message (which names what is accepted),
// or, for PERMISSION_DENIED, that polard at `endpoint` did not accept this key and why.
std::string refusal_text(const polar::v1::Reply &reply, std::string_view command, const std::string &endpoint);
// Prints refusal_text() to stderr; returns 1.
int report_refusal(const polar::v1::Reply &reply, std::string_view command, const std::string &endpoint);

// One exchange with the target, waiting `timeout` (default: the target's --timeout). The
// reply, or nullopt after printing why there is none ("polarctl COMMAND: ..."): no
// answer, a refused handshake, or polard's refusal. The command then exits 1.
std::optional<ControlReply> ask_daemon(const DaemonTarget &target, const polar::v1::Request &request,
                                       std::string_view command,
                                       std::optional<std::chrono::milliseconds> timeout = std::nullopt);

} // namespace polarctl

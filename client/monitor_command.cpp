// polarctl monitor: one status line per interval until Ctrl-C (or --count lines).
#include <algorithm>
#include <iostream>
#include <optional>

#include "commands.h"
#include "control_client.h"
#include "daemon_target.h"
#include "monitor_line.h"
#include "stop_signal.h"

namespace polarctl {

int monitor_command(Args args) {
  OptionParser p("polarctl monitor (--endpoint URL | --serial S) [--interval S] [--count N]",
                 "Prints one line per interval from polard's status until Ctrl-C: state, fps in/out,\n"
                 "drops by cause (cumulative; +N = new since the line before), latency p50/p99\n"
                 "(arrival to publish) and processing queue depth. Exit status 0 on Ctrl-C/SIGTERM\n"
                 "or after --count lines; 1 if polard does not answer the first request.");
  add_target_options(p);
  p.add_value("interval", "S", "seconds between lines, 0.1 to 3600", "1");
  p.add_value("count", "N", "stop after N lines; 0 = until Ctrl-C", "0");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  std::string error;
  const double interval = p.real("interval", 0.1, 3600.0, error).value_or(1.0);
  const long count = error.empty() ? p.integer("count", 0, 1000000000, error).value_or(0) : 0;
  if (!error.empty())
    return p.usage_error(error);
  auto target = parse_target(p);
  if (!target)
    return 2;

  const StopSignal stop;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(interval));
  auto next = std::chrono::steady_clock::now();
  std::optional<polar::v1::StatusReply> previous;
  for (long lines = 0; count == 0 || lines < count; ++lines) {
    auto reply = exchange(target->control_endpoint, status_request("monitor"), target->timeout, target->curve_client());
    if (stop.requested())
      break;
    if (!reply.ok() || reply->reply.has_error()) {
      const std::string why = reply.ok() ? reply->reply.error().message() : reply.message();
      if (!previous) { // nothing to monitor: say so and fail
        if (reply.ok())
          return report_refusal(reply->reply, "monitor", target->control_endpoint);
        std::cerr << "polarctl monitor: " << why << "\n";
        return 1;
      }
      // The daemon went away (restart?): report it and keep polling.
      std::cout << clock_text() << " no status: " << why << std::endl;
    } else {
      std::cout << monitor_line(reply->reply.status(), previous ? &*previous : nullptr, clock_text()) << std::endl;
      previous = reply->reply.status();
    }
    next += period;
    if (count != 0 && lines + 1 >= count)
      break;
    if (stop.sleep_until(next))
      break;
    next = std::max(next, std::chrono::steady_clock::now() - period); // a slow answer: no catch-up burst
  }
  return 0;
}

} // namespace polarctl

// polarctl trigger: polard fires its camera's software trigger (TriggerRequest, header only)
// and polarctl prints the frame it produced (trigger_reply.h has the line and the JSON).
#include <iostream>

#include "commands.h"
#include "daemon_target.h"
#include "option_parser.h"
#include "trigger_options.h"
#include "trigger_reply.h"
#include "trigger_time.h"

namespace polarctl {

int trigger_command(Args args) {
  OptionParser p("polarctl trigger (--endpoint URL | --serial S) [--at TIME] [--timeout MS] [--id N] [--json]",
                 "Has polard fire its camera's software trigger ([camera] trigger = software) and prints the\n"
                 "frame it produced, one line:\n"
                 "  trigger ID -> frame N (camera S, timestamp T ns[, device time H ns +- U ns], issued UTC,\n"
                 "  acknowledged after X ms)\n"
                 "--timeout is also how long polard waits for the frame, counted from --at. Exit 0, 1 when\n"
                 "polard refuses (FAILED_PRECONDITION: not in software trigger mode; BUSY; UNAVAILABLE;\n"
                 "TIMEOUT) or does not answer, 2 on a usage error.");
  add_target_options(p);
  p.add_value("at", "TIME", "when: +SECONDS from now (e.g. +0.5, at most +10) or CLOCK_REALTIME ns (default: at once)");
  p.add_value("id", "N", "the trigger's id, echoed in the frame header (default: random)");
  p.add_flag("json", "print one JSON object: camera_serial, trigger_id, frame_id, timestamp_ns, host_timestamp_ns, "
                     "device_time, scheduled_ns, issued_ns, acknowledged_ns");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  auto target = parse_target(p);
  if (!target)
    return 2;
  auto settings = trigger_settings(p, target->timeout);
  if (!settings)
    return 2;
  settings->header_only = true;
  const auto wait = trigger_reply_wait(*settings, realtime_ns(), std::chrono::seconds(2));
  auto reply = ask_daemon(*target, trigger_request("trigger", *settings), "trigger", wait);
  if (!reply)
    return 1;
  if (!reply->reply.has_snapshot()) {
    std::cerr << "polarctl trigger: polard's reply is not a snapshot\n";
    return 1;
  }
  const auto &header = reply->reply.snapshot().header();
  if (auto mismatch = trigger_mismatch(header, settings->trigger_id); !mismatch.empty()) {
    std::cerr << "polarctl trigger: " << mismatch << "\n";
    return 1;
  }
  std::cout << (p.has("json") ? trigger_json(header) : trigger_line(header)) << "\n";
  return 0;
}

} // namespace polarctl

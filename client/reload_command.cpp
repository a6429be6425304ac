// polarctl reload: polard re-reads its config file (as SIGHUP does), including the
// authorised keys of [security]: how to grant or revoke a key without a restart.
#include <iostream>

#include "commands.h"
#include "daemon_target.h"
#include "views/json_text.h"

namespace polarctl {

int reload_command(Args args) {
  OptionParser p("polarctl reload (--endpoint URL | --serial S) [--dry-run] [--json]",
                 "Makes polard re-read the config file it was started with (like SIGHUP) and prints\n"
                 "what changed. The [security] authorized_keys are re-read every time, so an edited\n"
                 "file grants or revokes keys at once (a removed key loses access at its next request;\n"
                 "its subscribers are cut off). A config polard would refuse is refused, naming the\n"
                 "problem, and the running one is kept. Needs a key with role control under CURVE.");
  add_target_options(p);
  p.add_flag("dry-run", "check the file and say what would change; apply nothing");
  p.add_flag("json", "print the ReloadConfigReply as JSON");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  auto target = parse_target(p);
  if (!target)
    return 2;
  auto request = new_request("reload");
  request.mutable_reload_config()->set_dry_run(p.has("dry-run"));
  auto reply = ask_daemon(*target, request, "reload");
  if (!reply)
    return 1;
  const auto &r = reply->reply.reload_config();
  if (p.has("json")) {
    std::cout << polar::views::json_of(r);
    return 0;
  }
  std::cout << (r.applied() ? "reloaded" : "dry run: nothing applied") << "; ";
  if (r.changed_keys().empty()) {
    std::cout << "no value changed";
  } else {
    std::cout << (r.applied() ? "changed " : "would change ");
    for (int i = 0; i < r.changed_keys_size(); ++i)
      std::cout << (i ? ", " : "") << r.changed_keys(i);
  }
  if (r.stream_restarted())
    std::cout << " (the camera stream restarted)";
  std::cout << "\n";
  for (const auto &w : r.warnings())
    std::cout << "warning: " << w << "\n";
  return 0;
}

} // namespace polarctl

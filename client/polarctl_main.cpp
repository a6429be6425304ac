// polarctl: the client side of polard: status, snapshot, monitor, get/set, record talk to
// a running daemon; demosaic and model work offline.
#include <algorithm>
#include <iostream>
#include <string_view>
#include <vector>

#include "commands.h"

namespace {

struct Command {
  std::string_view name;
  int (*run)(polarctl::Args);
  std::string_view summary;
};

constexpr Command kCommands[] = {
    {"status", polarctl::status_command, "state of a running polard (camera, rates, drops, latency)"},
    {"snapshot", polarctl::snapshot_command, "save the next full frame: raw, planes, previews, metadata"},
    {"trigger", polarctl::trigger_command, "fire the camera's software trigger, print the frame it produced"},
    {"monitor", polarctl::monitor_command, "one line per second: fps, drops, latency, queue (until Ctrl-C)"},
    {"get", polarctl::get_command, "read camera features (ExposureTime, Gain, ...)"},
    {"set", polarctl::set_command, "set one camera feature on the running camera"},
    {"reload", polarctl::reload_command, "make polard re-read its config and authorised keys (like SIGHUP)"},
    {"record", polarctl::record_command, "record raw mosaics + metadata from the stream to REC.h5 or a directory"},
    {"info", polarctl::info_command, "summarise a recording (REC.h5): camera, frames, rate, losses, compression"},
    {"demosaic", polarctl::demosaic_command, "demosaic offline: a raw mosaic file, or a recording / directory (--output)"},
    {"model", polarctl::model_command, "PFADN model files: import-keras, info"},
    {"keygen", polarctl::keygen_command, "CURVE key pair for polard or a client (PREFIX.key, PREFIX.key_secret)"},
};

int usage(std::ostream &out, int status) {
  out << "usage: polarctl COMMAND [options]   (polarctl COMMAND --help for each)\n\ncommands:\n";
  for (const auto &c : kCommands)
    out << "  " << c.name << std::string(12 - c.name.size(), ' ') << c.summary << "\n";
  out << "  version     print the version\n";
  return status;
}

} // namespace

int main(int argc, char **argv) {
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (args.empty())
    return usage(std::cerr, 2);
  const std::string_view name = args.front();
  if (name == "--help" || name == "-h" || name == "help")
    return usage(std::cout, 0);
  if (name == "version" || name == "--version") {
    std::cout << "polarctl " << POLAR_VERSION << "\n";
    return 0;
  }
  // `record --on-daemon`: polard records itself (client/record_on_daemon_command.cpp).
  if (name == "record" && std::find(args.begin(), args.end(), "--on-daemon") != args.end())
    return polarctl::record_on_daemon_command(polarctl::Args(args).subspan(1));
  for (const auto &c : kCommands)
    if (c.name == name)
      return c.run(polarctl::Args(args).subspan(1));
  std::cerr << "polarctl: unknown command '" << name << "'\n";
  return usage(std::cerr, 2);
}

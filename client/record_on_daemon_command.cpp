// polarctl record --on-daemon: polard records itself (the start_recording request), into
// its [record] directory, at sensor rate and with no network hop for the frames; this
// command starts it, shows its progress from polard's status and stops it on Ctrl-C or when
// polard reports its end (--frames, --seconds). --stop ends a recording started elsewhere.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "commands.h"
#include "daemon_target.h"
#include "stop_signal.h"

namespace polarctl {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kPollInterval = std::chrono::milliseconds(500);
constexpr auto kPlainLineEvery = std::chrono::seconds(5); // progress lines when not on a terminal

std::string figures(const polar::v1::RecordingStatus &r) {
  char text[256];
  std::snprintf(text, sizeof text, "%llu frames written, %llu lost, %.1f s, writer queue %u/%u, %.1f ms/frame",
                static_cast<unsigned long long>(r.frames_written()), static_cast<unsigned long long>(r.frames_lost()),
                r.seconds(), r.queue_depth(), r.queue_capacity(), r.write_ms_p50());
  return text;
}

// The final line; 1 when the recording ended with an error.
int report_end(const polar::v1::RecordingStatus &r) {
  std::cout << "polard recorded " << r.file() << ": " << figures(r) << " (ended: " << r.ended_by() << ")\n";
  if (!r.error().empty()) {
    std::cerr << "polarctl record: the recording failed: " << r.error() << "\n";
    return 1;
  }
  return 0;
}

int stop_recording(const DaemonTarget &target) {
  auto request = new_request("record --on-daemon --stop");
  request.mutable_stop_recording();
  auto reply = ask_daemon(target, request, "record");
  if (!reply)
    return 1;
  polar::v1::RecordingStatus r = reply->reply.stop_recording().recording();
  // Still writing its queued frames: the end shows in status.
  while (r.active()) {
    std::this_thread::sleep_for(kPollInterval);
    auto status = ask_daemon(target, status_request("record --on-daemon --stop"), "record");
    if (!status)
      return 1;
    if (status->reply.status().recording().file() != r.file())
      break;
    r = status->reply.status().recording();
  }
  return report_end(r);
}

} // namespace

int record_on_daemon_command(Args all) {
  // "--on-daemon NAME" or "--on-daemon --stop": the name is taken out before the parser, so
  // that --on-daemon reads like the mode it is.
  std::vector<std::string_view> args;
  std::string name;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i] == "--on-daemon") {
      if (i + 1 < all.size() && !all[i + 1].starts_with("-"))
        name = std::string(all[++i]);
      continue;
    }
    args.push_back(all[i]);
  }
  OptionParser p("polarctl record --on-daemon NAME [--frames N | --seconds S] [--compression C] [--detach] "
                 "(--endpoint URL | --serial S)\n       polarctl record --on-daemon --stop (--endpoint URL | --serial S)",
                 "polard records every good frame its camera delivers (sensor codes, before the demosaic\n"
                 "queue, so at sensor rate whatever the demosaicer keeps up with) into NAME in its\n"
                 "[record] directory (docs/recording.md): an HDF5 file of raw mosaics and per-frame\n"
                 "metadata. NAME is a file name only ([A-Za-z0-9._-], ending .h5 or .hdf5) of a file that\n"
                 "does not exist. One recording at a time; needs a key with role control under CURVE.\n"
                 "Shows progress from polard's status until --frames, --seconds or Ctrl-C (which stops\n"
                 "the recording; the file is complete). --detach: start it and return; --stop ends it.");
  add_target_options(p);
  p.add_flag("stop", "stop the recording polard is making and print its figures");
  p.add_value("frames", "N", "stop after N frames, 1 to 1000000000");
  p.add_value("seconds", "S", "stop after S seconds, up to 1e7");
  p.add_value("compression", "C", "none, deflate[:N] or shuffle-deflate[:N]; default: polard's [record] compression");
  p.add_flag("detach", "start the recording and return (stop it with --stop)");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  if (p.has("stop") && (!name.empty() || p.has("frames") || p.has("seconds") || p.has("compression") ||
                        p.has("detach")))
    return p.usage_error("--stop takes no NAME, --frames, --seconds, --compression or --detach");
  if (!p.has("stop") && name.empty())
    return p.usage_error("--on-daemon needs NAME (a file name in polard's [record] directory) or --stop");
  if (p.has("frames") && p.has("seconds"))
    return p.usage_error("give --frames N or --seconds S, not both");
  std::string error;
  const long frames = p.has("frames") ? p.integer("frames", 1, 1000000000, error).value_or(0) : 0;
  const double seconds = p.has("seconds") ? p.real("seconds", 0.001, 1e7, error).value_or(0) : 0;
  if (!error.empty())
    return p.usage_error(error);
  auto target = parse_target(p);
  if (!target)
    return 2;
  if (p.has("stop"))
    return stop_recording(*target);

  const StopSignal stop; // before the start: a Ctrl-C from here on stops the recording
  auto request = new_request("record --on-daemon");
  auto *start = request.mutable_start_recording();
  start->set_name(name);
  start->set_max_frames(std::uint64_t(frames));
  start->set_max_seconds(seconds);
  start->set_compression(p.value("compression").value_or(""));
  auto reply = ask_daemon(*target, request, "record");
  if (!reply)
    return 1;
  const std::string file = reply->reply.start_recording().recording().file();
  std::cout << "polard records to " << file << " (" << reply->reply.start_recording().recording().compression()
            << ")" << std::endl;
  if (p.has("detach"))
    return 0;

  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  auto last_line = Clock::now();
  for (;;) {
    if (stop.sleep_until(Clock::now() + kPollInterval)) {
      if (terminal)
        std::cerr << "\n";
      return stop_recording(*target);
    }
    auto status = ask_daemon(*target, status_request("record --on-daemon"), "record");
    if (!status)
      return 1;
    const auto &r = status->reply.status().recording();
    if (r.file() != file) {
      std::cerr << "polarctl record: polard no longer reports the recording " << file << " (it reports '" << r.file()
                << "': restarted?)\n";
      return 1;
    }
    if (!r.active()) {
      if (terminal)
        std::cerr << "\n";
      return report_end(r);
    }
    if (terminal) {
      std::cerr << "\r" << figures(r) << "   " << std::flush;
    } else if (Clock::now() - last_line >= kPlainLineEvery) {
      std::cerr << figures(r) << "\n";
      last_line = Clock::now();
    }
  }
}

} // namespace polarctl

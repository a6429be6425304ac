#pragma once
// polarctl snapshot --trigger: one camera's triggered frame to files (as a snapshot), or the
// synchronised capture of several: one trigger id and one at_host_ns for every daemon, the
// requests sent concurrently (one thread and one DEALER each: every reply may be ~100 MB of
// planes), each camera's files in DIR/<serial>/ and DIR/manifest.json (capture_manifest.h).
#include <chrono>
#include <string>
#include <vector>

#include "daemon_target.h"
#include "trigger_reply.h"

namespace polarctl {

// One daemon's answer to the trigger: the reply (header.trigger matching), or why there is
// none, and the name of its camera (the reply's serial; for a miss, --serial, else the serial
// a status request reports, else the endpoint).
struct TriggerOutcome {
  std::optional<ControlReply> reply;
  std::string error; // "" when reply is set
  std::string camera;
};

// Sends `settings` (at_host_ns already chosen) to every target at once and waits for every
// answer; `transfer` is the extra wait for a reply's planes (trigger_reply_wait()).
std::vector<TriggerOutcome> trigger_all(const std::vector<DaemonTarget> &targets, const TriggerSettings &settings,
                                        std::string_view command, std::chrono::milliseconds transfer);

// One target: its triggered frame as a snapshot's files in `dir` (no manifest). 0, or 1 with
// the reason on stderr.
int triggered_snapshot(const DaemonTarget &target, TriggerSettings settings, const std::string &dir);

// Two or more targets: nothing listening at an endpoint is a miss at once (a plain TCP connect,
// before at_host_ns is chosen); then at_host_ns = now + `margin` unless settings give one. 0 when
// every camera delivered; 1 when any missed (each named on stderr and in the manifest, the
// others' files written) or nothing could be written. Files are staged (core/staged_files.h) and
// the manifest written last, an older DIR/manifest.json removed first: a run that fails leaves no
// manifest.
int synchronised_snapshot(const std::vector<DaemonTarget> &targets, TriggerSettings settings,
                          std::chrono::milliseconds margin, const std::string &dir);

} // namespace polarctl

// polarctl status and snapshot: the commands that talk to a running polard (snapshot --trigger:
// synchronised_snapshot.h).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "commands.h"
#include "control_client.h"
#include "daemon_target.h"
#include "option_parser.h"
#include "security_lines.h"
#include "snapshot_reply_files.h"
#include "synchronised_snapshot.h"
#include "trigger_options.h"
#include "trigger_status_line.h"
#include "trigger_time.h"
#include "views/json_text.h"

namespace polarctl {
namespace {

std::string ms(std::uint64_t ns) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << double(ns) / 1e6 << " ms";
  return s.str();
}

int plain_snapshot(const DaemonTarget &target, const std::string &dir) {
  const auto timeout = target.timeout;
  auto request = new_request("snapshot");
  request.mutable_snapshot()->set_timeout_ms(std::uint32_t(std::min<long>(timeout.count(), 30000)));
  // polard answers by the deadline (the frame, or TIMEOUT), but a full-frame snapshot
  // is ~100 MB of planes: on a loaded machine serialising and moving it takes seconds,
  // so the wait for the reply is longer than the snapshot's own timeout.
  constexpr auto kTransferMargin = std::chrono::seconds(15);
  auto reply = ask_daemon(target, request, "snapshot", timeout + kTransferMargin);
  if (!reply)
    return 1;
  const auto &header = reply->reply.snapshot().header();
  // Staged files (snapshot_reply_files.h): a failed run leaves nothing that looks finished.
  if (auto s = write_snapshot_files(header, reply->planes, dir); !s.ok()) {
    std::cerr << "polarctl: " << s.message() << "\n";
    return 1;
  }
  std::cout << "snapshot of frame " << header.frame_id() << " (" << header.roi().width() << "x"
            << header.roi().height() << " " << header.pixel_format() << ") -> " << dir << "\n";
  return 0;
}

} // namespace

int status_command(Args args) {
  OptionParser p("polarctl status (--endpoint URL | --serial S) [--json]",
                 "Shows the state of a running polard: camera, rates, drops, latency, demosaic, security\n"
                 "(mechanism, authorised keys, refusals, subscribers by key name).");
  add_target_options(p);
  p.add_flag("json", "print the full StatusReply as JSON");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  auto target = parse_target(p);
  if (!target)
    return 2;
  auto reply = ask_daemon(*target, status_request("status"), "status");
  if (!reply)
    return 1;
  const auto &s = reply->reply.status();
  if (p.has("json")) {
    std::cout << polar::views::json_of(s);
    return 0;
  }
  const auto &d = s.drops();
  std::cout << std::fixed << std::setprecision(1)                                                         //
            << "camera      " << s.camera().serial() << "  " << s.camera().vendor() << " " << s.camera().model()
            << "\n"
            << "state       " << polar::v1::CameraState_Name(s.state()).substr(13)
            << (s.last_error().empty() ? "" : "  (last error: " + s.last_error() + ")") << "\n"
            << "frames      " << s.frames_received() << " received, " << s.frames_published() << " published, "
            << s.reconnects() << " reconnects, " << s.worker_crashes() << " camera worker crashes\n"
            << "rates       " << s.fps_in() << " fps in, " << s.fps_out() << " fps out\n"
            << "drops       incomplete " << d.incomplete_buffers() << ", timeouts " << d.buffer_timeouts()
            << ", underruns " << d.buffer_underruns() << ", errors " << d.buffer_errors() << ", never arrived "
            << d.frame_id_gaps() << ", rejected " << d.rejected_frames() << ", queue full " << d.queue_full()
            << ", processing " << d.processing_errors() << ", publish " << d.publish_errors() << "\n"
            << "skipped     " << d.skipped_frames() << " for a newer frame (overload "
            << (s.overload().empty() ? "?" : s.overload()) << ")\n"
            << "latency     p50 " << ms(s.latency().p50_ns()) << ", p90 " << ms(s.latency().p90_ns()) << ", p99 "
            << ms(s.latency().p99_ns()) << " (" << s.latency().samples() << " frames)\n"
            << "processing  p50 " << ms(s.processing().p50_ns()) << ", p99 " << ms(s.processing().p99_ns())
            << " (" << s.processing().samples() << " frames)\n"
            << "queue       " << s.queue_depth() << " / " << s.queue_capacity() << "\n"
            << "demosaic    " << s.demosaic().method()
            << (s.demosaic().model_name().empty() ? "" : " (" + s.demosaic().model_name() + ")") << ", "
            << s.demosaic().kernel_tier() << " kernels, " << s.demosaic().threads() << " threads"
            << (s.demosaic().precision().empty() ? "" : ", " + s.demosaic().precision()) << "\n";
  if (s.has_camera_temperature_c())
    std::cout << "temperature " << s.camera_temperature_c() << " °C\n";
  if (s.has_device_clock()) { // docs/timing.md
    const auto &t = s.device_clock();
    char line[160];
    if (t.source() == polar::v1::DeviceTime::SOURCE_PTP)
      std::snprintf(line, sizeof line, "clock       camera on PTP time, mapped within %.1f µs (its offset from master)\n",
                    double(t.uncertainty_ns()) * 1e-3);
    else
      std::snprintf(line, sizeof line,
                    "clock       camera %+.2f ppm against the host, mapped within %.1f µs (fit of %u frames), %llu resets\n",
                    t.drift_ppm(), double(t.uncertainty_ns()) * 1e-3, t.frames(),
                    static_cast<unsigned long long>(t.resets()));
    std::cout << line;
  }
  if (s.has_ptp()) { // [camera] ptp: the camera's IEEE 1588 state (docs/timing.md, "PTP")
    const auto &p = s.ptp();
    std::cout << "ptp         " << (p.enabled() ? "enabled, " : "disabled, ") << p.status();
    if (p.has_offset_from_master_ns())
      std::cout << ", offset from master " << (p.offset_from_master_ns() >= 0 ? "+" : "") << p.offset_from_master_ns()
                << " ns";
    std::cout << ", timescale " << p.timescale() << (p.in_use() ? ", timestamps used as host time" : "") << "\n";
  }
  if (s.has_trigger()) // [camera] trigger and the software triggers polard fired (docs/timing.md)
    std::cout << trigger_status_line(s.trigger()) << "\n";
  if (s.has_recording()) { // polard's own recorder (record --on-daemon)
    const auto &r = s.recording();
    std::cout << "recording   " << (r.active() ? "to " : "ended (" + r.ended_by() + "): ") << r.file() << ", "
              << r.frames_written() << " frames written, " << r.frames_lost() << " lost, writer queue "
              << r.queue_depth() << " / " << r.queue_capacity() << (r.error().empty() ? "" : ", error: " + r.error())
              << "\n";
  }
  std::cout << "uptime      " << s.uptime_s() << " s, polard " << s.daemon_version() << "\n";
  for (const auto &t : s.topics())
    std::cout << "topic       " << t << " on " << s.config().publish_endpoint() << "\n";
  for (const auto &line : security_lines(s.security()))
    std::cout << line << "\n";
  if (s.has_http()) { // [http]: the web view, /metrics, /healthz (docs/web.md)
    const auto &h = s.http();
    std::cout << "web         " << h.endpoint() << (h.tls() ? " (TLS" : " (no TLS")
              << (h.token_required() ? ", token)" : ", no token)") << ", " << h.viewers() << " viewers of "
              << h.max_viewers() << ", " << h.requests() << " requests, " << h.requests_denied() << " denied, "
              << h.requests_rejected() << " rejected\n";
  }
  return 0;
}

int snapshot_command(Args args) {
  OptionParser p("polarctl snapshot (--endpoint URL | --serial S) -o DIR\n"
                 "       polarctl snapshot --trigger (--endpoint URL | --serial S)... -o DIR [--at TIME] [--id N] "
                 "[--sync-margin S]",
                 "Saves the next full frame: raw.png (16-bit sensor codes), intensity/aolp/dolp/s1/s2.tiff\n"
                 "(32-bit float, units of proto/README.md), previews and metadata.json.\n"
                 "--trigger: the frame of a software trigger polard fires ([camera] trigger = software).\n"
                 "With several daemons (--endpoint or --serial, once each) a synchronised capture: one\n"
                 "trigger id and one time for all, fired by each daemon at that CLOCK_REALTIME time; each\n"
                 "camera's files go to DIR/<serial>/ and DIR/manifest.json lists the frames, their times,\n"
                 "their spread and the cameras that missed (exit 1 if any did; docs/timing.md).");
  add_target_options(p);
  p.add_value("output-dir", "DIR", "where the files go (created if missing)");
  p.add_alias("-o", "output-dir");
  p.add_flag("trigger", "fire a software trigger and save its frame (several daemons: synchronised)");
  p.add_value("at", "TIME", "--trigger: when: +SECONDS from now or CLOCK_REALTIME ns (one daemon: at once; "
                            "several: now + --sync-margin)");
  p.add_value("id", "N", "--trigger: the trigger id (default: random)");
  p.add_value("sync-margin", "S", "several daemons: fire this many seconds after the requests go out", "0.5");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  if (!p.has("output-dir")) {
    return p.usage_error("-o DIR is required");
  }
  const std::string dir = *p.value("output-dir");
  if (!p.has("trigger")) {
    for (const std::string name : {"at", "id", "sync-margin"})
      if (p.has(name))
        return p.usage_error("--" + name + " needs --trigger");
    if (p.values("endpoint").size() + p.values("serial").size() > 1)
      return p.usage_error("several daemons take one frame each of the same trigger: add --trigger");
    auto target = parse_target(p);
    if (!target)
      return 2;
    return plain_snapshot(*target, dir);
  }
  auto targets = parse_targets(p);
  if (!targets)
    return 2;
  auto settings = trigger_settings(p, targets->front().timeout);
  if (!settings)
    return 2;
  if (targets->size() == 1) {
    if (p.has("sync-margin"))
      return p.usage_error("--sync-margin is for several daemons; give one --at TIME");
    return triggered_snapshot(targets->front(), *settings, dir);
  }
  if (p.has("at") && p.has("sync-margin"))
    return p.usage_error("give --at TIME or --sync-margin S, not both");
  std::string error;
  const auto margin = p.real("sync-margin", 0.0, kMaxTriggerLeadSeconds, error);
  if (!error.empty())
    return p.usage_error(error);
  return synchronised_snapshot(*targets, *settings, std::chrono::milliseconds(std::lround(margin.value_or(0.5) * 1000)),
                               dir);
}

} // namespace polarctl

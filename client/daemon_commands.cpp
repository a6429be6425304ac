// polarctl status and snapshot: the commands that talk to a running polard.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "commands.h"
#include "control_client.h"
#include "core/staged_files.h"
#include "daemon_target.h"
#include "option_parser.h"
#include "security_lines.h"
#include "views/json_text.h"
#include "views/snapshot_files.h"

namespace polarctl {
namespace {

std::string ms(std::uint64_t ns) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << double(ns) / 1e6 << " ms";
  return s.str();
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
    std::snprintf(line, sizeof line, "clock       camera %+.2f ppm against the host, mapped within %.1f µs (fit of %u frames), %llu resets\n",
                  t.drift_ppm(), double(t.uncertainty_ns()) * 1e-3, t.frames(), static_cast<unsigned long long>(t.resets()));
    std::cout << line;
  }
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
  OptionParser p("polarctl snapshot (--endpoint URL | --serial S) -o DIR",
                 "Saves the next full frame: raw.png (16-bit sensor codes), intensity/aolp/dolp/s1/s2.tiff\n"
                 "(32-bit float, units of proto/README.md), previews and metadata.json.");
  add_target_options(p);
  p.add_value("output-dir", "DIR", "where the files go (created if missing)");
  p.add_alias("-o", "output-dir");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  if (!p.has("output-dir")) {
    return p.usage_error("-o DIR is required");
  }
  auto target = parse_target(p);
  if (!target)
    return 2;
  const auto timeout = target->timeout;
  auto request = new_request("snapshot");
  request.mutable_snapshot()->set_timeout_ms(std::uint32_t(std::min<long>(timeout.count(), 30000)));
  // polard answers by the deadline (the frame, or TIMEOUT), but a full-frame snapshot
  // is ~100 MB of planes: on a loaded machine serialising and moving it takes seconds,
  // so the wait for the reply is longer than the snapshot's own timeout.
  constexpr auto kTransferMargin = std::chrono::seconds(15);
  auto reply = ask_daemon(*target, request, "snapshot", timeout + kTransferMargin);
  if (!reply)
    return 1;
  const auto &header = reply->reply.snapshot().header();
  if (std::size_t(header.planes_size()) != reply->planes.size()) {
    std::cerr << "polarctl: snapshot header describes " << header.planes_size() << " planes but "
              << reply->planes.size() << " arrived\n";
    return 1;
  }
  const std::string dir = *p.value("output-dir");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "polarctl: cannot create '" << dir << "': " << ec.message() << "\n";
    return 1;
  }
  // The reply's planes as the images of a snapshot (views/snapshot_files.h makes the files,
  // the same ones the web view's /snapshot.zip holds).
  polar::views::SnapshotImages images;
  images.header = header;
  for (int i = 0; i < header.planes_size(); ++i) {
    const auto &d = header.planes(i);
    const auto &part = reply->planes[std::size_t(i)];
    const int w = int(d.width()), h = int(d.height());
    const std::size_t bytes_per = d.dtype() == polar::v1::PLANE_DTYPE_F32 ? 4 : d.dtype() == polar::v1::PLANE_DTYPE_U16 ? 2 : 1;
    if (part.size() != std::size_t(w) * std::size_t(h) * bytes_per) {
      std::cerr << "polarctl: plane " << i << " has " << part.size() << " bytes, its descriptor says " << w << "x"
                << h << "\n";
      return 1;
    }
    if (d.kind() == polar::v1::PLANE_KIND_RAW && d.dtype() == polar::v1::PLANE_DTYPE_U16) {
      polar::ImageU16 codes(w, h);
      std::memcpy(codes.data(), part.data(), part.size());
      images.raw_codes = std::move(codes);
      continue;
    }
    if (d.dtype() != polar::v1::PLANE_DTYPE_F32)
      continue;
    polar::ImageF *plane = nullptr;
    switch (d.kind()) {
    case polar::v1::PLANE_KIND_INTENSITY: plane = &images.planes.s0; break;
    case polar::v1::PLANE_KIND_AOLP: plane = &images.planes.aolp; break;
    case polar::v1::PLANE_KIND_DOLP: plane = &images.planes.dolp; break;
    case polar::v1::PLANE_KIND_S1: plane = &images.planes.s1; break;
    case polar::v1::PLANE_KIND_S2: plane = &images.planes.s2; break;
    default: break;
    }
    if (!plane)
      continue;
    plane->resize(w, h);
    std::memcpy(plane->data(), part.data(), part.size());
  }
  auto files = polar::views::snapshot_files(images);
  if (!files.ok()) {
    std::cerr << "polarctl: snapshot: " << files.message() << "\n";
    return 1;
  }
  // Every file is staged first and renamed into place only when all were written, so a
  // failed run (a full disk, a bad plane) leaves nothing that looks like a finished snapshot.
  polar::StagedFiles staged(dir);
  for (const auto &[name, bytes] : *files)
    if (auto s = staged.add(name, bytes); !s.ok()) {
      std::cerr << "polarctl: " << s.message() << "\n";
      return 1;
    }
  if (auto s = staged.commit(); !s.ok()) {
    std::cerr << "polarctl: " << s.message() << "\n";
    return 1;
  }
  std::cout << "snapshot of frame " << header.frame_id() << " (" << header.roi().width() << "x"
            << header.roi().height() << " " << header.pixel_format() << ") -> " << dir << "\n";
  return 0;
}

} // namespace polarctl

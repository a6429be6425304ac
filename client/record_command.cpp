// polarctl record: raw mosaics (and, with --planes, published planes) from polard's published stream to an HDF5 recording
// (-o REC.h5, record_hdf5.h) or to a directory in the recorded-frame layout of
// training/recorded.py, with an index and gap report.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "commands.h"
#include "control_client.h"
#include "daemon_target.h"
#include "config_summary.h"
#include "frame_subscriber.h"
#include "publish_endpoint.h"
#include "record_hdf5.h"
#include "recorded_frame.h"
#include "sequence_gaps.h"
#include "stop_signal.h"
#include "synchronised_record.h"
#include "trigger_options.h"
#include "trigger_time.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;

// Frames queued in the SUB socket while one is written; more would hold 100 MB each
// at full resolution. A slower disk shows up as reported gaps, never as a stall.
constexpr int kReceiveHwm = 4;

struct IndexEntry {
  std::string name;
  polar::v1::FrameHeader header;
};

bool write_index(const std::string &dir, const std::string &serial, const std::string &topic,
                 const std::string &endpoint, const std::vector<IndexEntry> &frames,
                 const std::vector<SequenceEvent> &events, std::uint64_t lost, bool complete) {
  std::ofstream out(dir + "/index.json");
  out << "{\n  \"camera_serial\": " << json_string(serial) << ",\n  \"topic\": " << json_string(topic)
      << ",\n  \"publish_endpoint\": " << json_string(endpoint) << ",\n  \"complete\": " << (complete ? "true" : "false")
      << ",\n  \"lost\": " << lost << ",\n  \"frames\": [";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto &h = frames[i].header;
    out << (i ? ",\n" : "\n") << "    {\"dir\": " << json_string(frames[i].name) << ", \"sequence\": " << h.sequence()
        << ", \"frame_id\": " << h.frame_id() << ", \"timestamp_ns\": " << h.timestamp_ns()
        << ", \"host_timestamp_ns\": " << h.host_timestamp_ns() << ", \"publisher_start_ns\": " << h.publisher_start_ns()
        << "}";
  }
  out << "\n  ],\n  \"gaps\": [";
  for (std::size_t i = 0; i < events.size(); ++i) {
    const auto &e = events[i];
    const char *kind = e.kind == SequenceEvent::Kind::Lost        ? "lost"
                       : e.kind == SequenceEvent::Kind::Restarted ? "restarted"
                                                                  : "backwards";
    out << (i ? ",\n" : "\n") << "    {\"kind\": \"" << kind << "\", \"after_sequence\": " << e.after_sequence
        << ", \"sequence\": " << e.sequence << ", \"missing\": " << e.missing << "}";
  }
  out << "\n  ]\n}\n";
  out.close();
  return bool(out);
}

std::string config_text(const polar::v1::ConfigSummary &config) {
  std::string text, section;
  for (const auto &e : config.entries()) {
    if (e.section() != section) {
      section = e.section();
      text += (text.empty() ? "[" : "\n[") + section + "]\n";
    }
    text += e.key() + " = " + e.value() + "\n";
  }
  return text;
}

// --planes LIST: [publish] planes names (config_summary.h plane_kind_named), raw excepted (it
// is /mosaic already), each once.
polar::Result<std::vector<RecordedPlane>> parse_planes(const std::string &list) {
  std::string accepted;
  for (int k = polar::v1::PlaneKind_MIN; k <= polar::v1::PlaneKind_MAX; ++k)
    if (k != polar::v1::PLANE_KIND_UNSPECIFIED && k != polar::v1::PLANE_KIND_RAW && polar::v1::PlaneKind_IsValid(k))
      accepted += (accepted.empty() ? "" : ", ") + plane_name(polar::v1::PlaneKind(k));
  std::vector<RecordedPlane> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = list.find(',', start);
    const std::string name = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto kind = plane_kind_named(name);
    if (!kind)
      return polar::Status::error("'" + name + "' is not a plane; accepted: " + accepted + ", comma-separated");
    if (*kind == polar::v1::PLANE_KIND_RAW)
      return polar::Status::error("'raw' is always recorded (as /mosaic, sensor codes); accepted: " + accepted);
    for (const RecordedPlane &p : out)
      if (p.kind == *kind)
        return polar::Status::error("'" + name + "' is listed twice");
    out.push_back({name, *kind});
    if (comma == std::string::npos)
      return out;
    start = comma + 1;
  }
}

// record --trigger: the options checked, then synchronised_record().
int triggered_record(const OptionParser &p) {
  for (const std::string name : {"seconds", "queue", "planes", "publish-endpoint"})
    if (p.has(name))
      return p.usage_error("--" + name + " is not for --trigger (captures are counted with --frames N)");
  if (!p.has("frames"))
    return p.usage_error("--trigger needs --frames N (the number of captures)");
  if (!p.has("output-dir"))
    return p.usage_error("--trigger needs -o DIR (a new or empty directory for DIR/<serial>.h5 and manifest.json)");
  SyncRecordOptions o;
  o.dir = *p.value("output-dir");
  if (is_hdf5_output(o.dir))
    return p.usage_error("--trigger records one file per camera: -o DIR, a directory, not '" + o.dir + "'");
  std::string error;
  const auto frames = p.integer("frames", 1, 1000000, error);
  if (!error.empty())
    return p.usage_error(error);
  o.captures = std::uint64_t(*frames);
  if (p.has("interval")) {
    const auto interval = p.real("interval", 0.001, 3600, error);
    if (!error.empty())
      return p.usage_error(error);
    o.interval = std::chrono::milliseconds(std::max(1L, std::lround(*interval * 1000)));
  }
  const auto margin = p.real("sync-margin", 0.0, kMaxTriggerLeadSeconds, error);
  if (!error.empty())
    return p.usage_error(error);
  o.margin = std::chrono::milliseconds(std::lround(margin.value_or(0.1) * 1000));
  if (p.has("compression")) {
    auto compression = polar::recording::Compression::parse(*p.value("compression"));
    if (!compression)
      return p.usage_error("--compression: " + compression.message());
    o.compression = *compression;
  }
  if (auto id = p.value("id")) {
    auto n = parse_trigger_id(*id);
    if (!n.ok())
      return p.usage_error(n.message());
    if (*n > std::numeric_limits<std::uint64_t>::max() - o.captures)
      return p.usage_error("--id " + *id + ": the last capture's id would pass 18446744073709551615");
    o.first_trigger_id = *n;
  } else {
    o.first_trigger_id = random_trigger_id() / 2 + 1; // room for N ids after it
  }
  auto targets = parse_targets(p);
  if (!targets)
    return 2;
  o.timeout = targets->front().timeout;
  o.progress = ::isatty(STDERR_FILENO) == 1;
  return synchronised_record(*targets, o);
}

} // namespace

int record_command(Args args) {
  // `record --on-daemon` (polard writes the file itself) never gets here: polarctl_main.cpp
  // dispatches it to record_on_daemon_command.cpp, which has its own options.
  OptionParser p("polarctl record (--endpoint URL | --serial S) -o REC.h5|DIR [--frames N | --seconds S] "
                 "[--planes LIST]\n"
                 "       polarctl record --trigger (--endpoint URL | --serial S)... --frames N [--interval S] -o DIR",
                 "Records raw mosaics from polard's stream <serial>/polar (its [publish] planes must\n"
                 "include raw).\n"
                 "-o REC.h5 (or .hdf5): one HDF5 file (docs/recording.md) of sensor codes and per-frame\n"
                 "metadata, written on its own thread behind a bounded queue (--queue): frames it cannot\n"
                 "take are counted and written into the file as losses, like sequence gaps. Until\n"
                 "--frames N, --seconds S or Ctrl-C (the file is then marked incomplete, and readable up\n"
                 "to its last frame). A progress line on a terminal. --planes intensity,aolp,dolp also\n"
                 "keeps those published planes beside the mosaic, as float32 physical values in\n"
                 "/planes/<name>; polard must publish them, at the raw mosaic's size.\n"
                 "-o DIR: the recorded-frame layout the training pipeline reads (docs/training.md):\n"
                 "DIR/frame000001/mosaic.png (16-bit sensor codes) and meta.json ({\"bits\", \"phase\":\n"
                 "\"dx,dy\", \"header\": the FrameHeader}), ..., plus DIR/index.json (frames, sequence\n"
                 "gaps); --frames N is required. To fine-tune, add truth_s0.tiff and truth_aolp.tiff to\n"
                 "each frame directory.\n"
                 "Lost messages (sequence gaps) are reported, not fatal. --timeout is also the longest\n"
                 "wait for each frame.\n"
                 "--trigger: a synchronised recording ([camera] trigger = software): N captures, one every\n"
                 "--interval S (at least as long as a capture's replies take); each capture one trigger id\n"
                 "and one time for every daemon, the raw plane only, each camera's frame appended to\n"
                 "DIR/<serial>.h5; DIR/manifest.json lists every capture's frames, times, spreads and\n"
                 "misses (exit 1 if any camera missed any capture; docs/timing.md). Ctrl-C stops after\n"
                 "the current capture.");
  add_target_options(p);
  p.add_value("output-dir", "REC.h5|DIR", "a new HDF5 recording (.h5, .hdf5), or an empty or new directory");
  p.add_alias("-o", "output-dir");
  p.add_value("frames", "N", "number of frames to record, 1 to 1000000");
  p.add_value("seconds", "S", "REC.h5: record for S seconds from the first frame (0.001 to 1e6)");
  p.add_value("compression", "C",
              "REC.h5: none (default), deflate[:N], shuffle-deflate[:N] (HDF5's built-in filters, N 1..9)");
  p.add_value("queue", "N", "REC.h5: frames the writer thread may fall behind, 1 to 4096 (default 32)");
  p.add_value("planes", "LIST",
              "REC.h5: published planes to store too, comma-separated [publish] planes names (intensity, aolp, "
              "dolp, s1, s2), each the raw mosaic's size");
  p.add_value("publish-endpoint", "URL", "subscribe here instead of the endpoint polard reports in its status");
  p.add_flag("trigger", "synchronised captures by software trigger, one or several daemons, to DIR/<serial>.h5");
  p.add_value("interval", "S", "--trigger: seconds from one capture's start to the next's (default 0.5)");
  p.add_value("sync-margin", "S", "--trigger: fire this many seconds after each capture's requests go out",
              "0.1");
  p.add_value("id", "N", "--trigger: the first capture's trigger id, the next N+1, ... (default: random)");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty())
    return p.usage_error("unexpected argument '" + p.positional().front() + "'");
  if (p.has("trigger"))
    return triggered_record(p);
  for (const std::string name : {"interval", "sync-margin", "id"})
    if (p.has(name))
      return p.usage_error("--" + name + " needs --trigger");
  if (!p.has("output-dir"))
    return p.usage_error("-o REC.h5 or -o DIR is required");
  const std::string dir = *p.value("output-dir");
  const bool hdf5 = is_hdf5_output(dir);
  std::string error;
  Hdf5RecordOptions h5;
  h5.path = dir;
  if (p.has("frames"))
    h5.frames = p.integer("frames", 1, 1000000, error);
  if (error.empty() && p.has("seconds"))
    h5.seconds = p.real("seconds", 0.001, 1e6, error);
  if (error.empty() && p.has("queue"))
    h5.queue_frames = std::size_t(p.integer("queue", 1, 4096, error).value_or(1));
  if (!error.empty())
    return p.usage_error(error);
  if (p.has("compression")) {
    auto compression = polar::recording::Compression::parse(*p.value("compression"));
    if (!compression)
      return p.usage_error("--compression: " + compression.message());
    h5.compression = *compression;
  }
  if (p.has("planes")) {
    auto planes = parse_planes(*p.value("planes"));
    if (!planes.ok())
      return p.usage_error("--planes: " + planes.message());
    h5.planes = std::move(*planes);
  }
  if (!hdf5) {
    for (const char *only : {"seconds", "compression", "queue", "planes"})
      if (p.has(only))
        return p.usage_error(std::string("--") + only + " is for an HDF5 recording (-o REC.h5); -o '" + dir +
                             "' is a directory");
    if (!h5.frames)
      return p.usage_error("--frames N is required with -o DIR");
  }
  const long frames = h5.frames.value_or(0);
  auto target = parse_target(p);
  if (!target)
    return 2;
  std::error_code ec;
  if (hdf5 && fs::exists(dir, ec)) {
    std::cerr << "polarctl record: -o '" << dir << "' exists; a recording is never overwritten\n";
    return 1;
  }
  if (!hdf5 && fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    std::cerr << "polarctl record: -o '" << dir << "' is not empty; give a new or empty directory\n";
    return 1;
  }

  // The status says where polard publishes (as bound), for which camera, and which planes.
  auto reply = ask_daemon(*target, status_request("record"), "record");
  if (!reply)
    return 1;
  const auto &status = reply->reply.status();
  std::string serial = status.camera().serial();
  if (serial.empty())
    serial = config_value(status.config(), "camera", "serial");
  const auto &planes = status.config().planes();
  if (std::find(planes.begin(), planes.end(), polar::v1::PLANE_KIND_RAW) == planes.end()) {
    std::cerr << "polarctl record: polard's stream " << serial << "/polar has no raw plane (it publishes "
              << plane_names(planes) << "); add raw to [publish] planes= in "
              << (status.config().path().empty() ? std::string("its config file") : status.config().path())
              << " and restart polard\n";
    return 1;
  }
  for (const RecordedPlane &wanted : h5.planes)
    if (std::find(planes.begin(), planes.end(), wanted.kind) == planes.end()) {
      std::cerr << "polarctl record: --planes " << wanted.name << ": polard's stream " << serial
                << "/polar has no " << wanted.name << " plane (it publishes " << plane_names(planes) << "); add "
                << wanted.name << " to [publish] planes= in "
                << (status.config().path().empty() ? std::string("its config file") : status.config().path())
                << " and restart polard\n";
      return 1;
    }
  const std::string endpoint =
      p.value("publish-endpoint")
          .value_or(reachable_publish_endpoint(status.config().publish_endpoint(), target->control_endpoint));
  const std::string topic = serial + "/polar";
  if (hdf5) {
    auto subscriber = FrameSubscriber::open(endpoint, topic, kReceiveHwm, target->curve_client());
    if (!subscriber.ok()) {
      std::cerr << "polarctl record: " << subscriber.message() << "\n";
      return 1;
    }
    h5.timeout = target->timeout;
    h5.config = config_text(status.config());
    h5.progress = ::isatty(STDERR_FILENO) == 1;
    return record_to_hdf5(h5, **subscriber, topic);
  }
  fs::create_directories(dir, ec);
  if (ec) {
    std::cerr << "polarctl record: cannot create '" << dir << "': " << ec.message() << "\n";
    return 1;
  }
  auto subscriber = FrameSubscriber::open(endpoint, topic, kReceiveHwm, target->curve_client());
  if (!subscriber.ok()) {
    std::cerr << "polarctl record: " << subscriber.message() << "\n";
    return 1;
  }

  const StopSignal stop;
  SequenceTracker tracker;
  std::vector<IndexEntry> index;
  std::vector<SequenceEvent> events;
  int result = 0;
  while (index.size() < std::size_t(frames)) {
    auto frame = (*subscriber)->next(target->timeout);
    if (stop.requested()) {
      std::cerr << "polarctl record: stopped by a signal after " << index.size() << " of " << frames << " frames\n";
      result = 1;
      break;
    }
    if (!frame.ok()) {
      std::cerr << "polarctl record: " << frame.message() << "\n";
      result = 1;
      break;
    }
    const auto &h = frame->header;
    int raw_at = -1;
    for (int i = 0; i < h.planes_size() && raw_at < 0; ++i)
      if (h.planes(i).kind() == polar::v1::PLANE_KIND_RAW)
        raw_at = i;
    if (raw_at < 0) {
      std::cerr << "polarctl record: the messages on " << topic << " carry no raw plane; add raw to [publish] planes= "
                << "in polard's config and restart it\n";
      result = 1;
      break;
    }
    if (auto event = tracker.check(h)) {
      std::cout << event->text() << std::endl;
      events.push_back(*event);
    }
    auto codes = raw_codes(h, h.planes(raw_at), frame->planes[std::size_t(raw_at)]);
    const std::string name = recorded_frame_name(index.size() + 1);
    polar::Status written = codes.ok() ? write_recorded_frame(dir, name, topic, h, *codes) : codes.status();
    if (!written.ok()) {
      std::cerr << "polarctl record: " << written.message() << "\n";
      result = 1;
      break;
    }
    index.push_back({name, h});
  }
  if (!write_index(dir, serial, topic, endpoint, index, events, tracker.lost(), result == 0)) {
    std::cerr << "polarctl record: could not write '" << dir << "/index.json'\n";
    return 1;
  }
  std::cout << "recorded " << index.size() << " frame(s) of " << topic << " to " << dir;
  if (!index.empty())
    std::cout << " (sequence " << index.front().header.sequence() << ".." << index.back().header.sequence() << ")";
  const auto gaps = std::count_if(events.begin(), events.end(),
                                  [](const SequenceEvent &e) { return e.kind == SequenceEvent::Kind::Lost; });
  std::cout << "; " << tracker.lost() << " message(s) lost in " << gaps << " gap(s)\n";
  return result;
}

} // namespace polarctl

#include "synchronised_record.h"

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "camera_directory.h"
#include "core/staged_files.h"
#include "endpoint_probe.h"
#include "record_hdf5.h"
#include "recorded_frame.h"
#include "recording/frame_recorder.h"
#include "stop_signal.h"
#include "synchronised_snapshot.h"
#include "trigger_time.h"

namespace polarctl {

namespace rec = polar::recording;

namespace {

// The wait for a reply's raw plane after the trigger's timeout (one plane, not a snapshot's six).
constexpr auto kTransferMargin = std::chrono::seconds(5);
constexpr std::size_t kQueueFrames = 32;

// Each line of `text` but the first indented by `spaces`.
std::string indented(const std::string &text, int spaces) {
  std::string out;
  const std::string pad(std::size_t(spaces), ' ');
  for (std::size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] == '\n' && i + 1 < text.size())
      out += pad;
  }
  return out;
}

// While it lives, SIGINT and SIGTERM wait (blocked in this thread and the threads it starts):
// a Ctrl-C during a capture must not interrupt its receives, it stops the run after the capture.
class DeferSignals {
public:
  DeferSignals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~DeferSignals() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  DeferSignals(const DeferSignals &) = delete;
  DeferSignals &operator=(const DeferSignals &) = delete;

private:
  sigset_t old_{};
};

int raw_plane_index(const polar::v1::FrameHeader &h) {
  for (int i = 0; i < h.planes_size(); ++i)
    if (h.planes(i).kind() == polar::v1::PLANE_KIND_RAW)
      return i;
  return -1;
}


// One camera's recording, opened at its first frame.
struct CameraFile {
  rec::RecordingInfo info;
  std::unique_ptr<rec::FrameRecorder> recorder;
};

std::string camera_text(const MissedCamera &m) {
  return m.camera == m.endpoint ? "at " + m.endpoint : m.camera + " (" + m.endpoint + ")";
}

} // namespace

std::string record_manifest_json(const RecordManifest &m) {
  std::ostringstream out;
  std::uint64_t missed = 0;
  for (const auto &c : m.captures)
    missed += c.missed.empty() ? 0 : 1;
  out << "{\n"
      << "  \"captures_requested\": " << m.captures_requested << ",\n"
      << "  \"captures_made\": " << m.captures.size() << ",\n"
      << "  \"interval_s\": " << m.interval_s << ",\n"
      << "  \"interrupted\": " << (m.interrupted ? "true" : "false") << ",\n"
      << "  \"missed_captures\": " << missed << ",\n"
      << "  \"cameras\": [";
  for (std::size_t i = 0; i < m.cameras.size(); ++i) {
    const auto &c = m.cameras[i];
    out << (i ? ",\n" : "\n") << "    {\"serial\": " << json_string(c.serial) << ", \"endpoint\": "
        << json_string(c.endpoint) << ", \"file\": " << (c.file.empty() ? "null" : json_string(c.file))
        << ", \"frames\": " << c.frames << "}";
  }
  out << (m.cameras.empty() ? "],\n" : "\n  ],\n") << "  \"captures\": [";
  for (std::size_t i = 0; i < m.captures.size(); ++i) {
    std::string one = manifest_json(m.captures[i], "file");
    one.insert(2, "  \"capture\": " + std::to_string(i + 1) + ",\n"); // after "{\n"
    while (!one.empty() && one.back() == '\n')
      one.pop_back();
    out << (i ? ",\n    " : "\n    ") << indented(one, 4);
  }
  out << (m.captures.empty() ? "]\n" : "\n  ]\n") << "}\n";
  return out.str();
}

int synchronised_record(const std::vector<DaemonTarget> &targets, const SyncRecordOptions &o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(o.dir, ec) && !fs::is_empty(o.dir, ec)) {
    std::cerr << "polarctl record: -o '" << o.dir << "' is not empty; give a new or empty directory\n";
    return 1;
  }
  fs::create_directories(o.dir, ec);
  if (ec) {
    std::cerr << "polarctl record: cannot create '" << o.dir << "': " << ec.message() << "\n";
    return 1;
  }

  const StopSignal stop;
  RecordManifest manifest;
  manifest.captures_requested = o.captures;
  manifest.interval_s = std::chrono::duration<double>(o.interval).count();
  for (const auto &t : targets)
    manifest.cameras.push_back({t.serial.empty() ? t.control_endpoint : t.serial, t.control_endpoint, "", 0});
  std::vector<CameraFile> files(targets.size());
  std::set<std::string> names_taken;
  bool failed = false;
  std::uint64_t missed_captures = 0;
  using clock = std::chrono::steady_clock;

  for (std::uint64_t k = 0; k < o.captures && !failed; ++k) {
    if (stop.requested()) {
      manifest.interrupted = true;
      break;
    }
    const auto started = clock::now();
    CaptureManifest capture;
    std::vector<TriggerOutcome> outcomes(targets.size());
    {
      const DeferSignals defer;
      // Nothing listening (polard stopped, a wrong port) is a miss now, not after the wait.
      std::vector<Reachability> reachable(targets.size());
      {
        std::vector<std::thread> probes;
        for (std::size_t i = 0; i < targets.size(); ++i)
          probes.emplace_back([&, i] { reachable[i] = probe_endpoint(targets[i].control_endpoint); });
        for (auto &t : probes)
          t.join();
      }
      std::vector<DaemonTarget> asked;
      for (std::size_t i = 0; i < targets.size(); ++i)
        if (reachable[i] != Reachability::Refused)
          asked.push_back(targets[i]);
      TriggerSettings settings;
      settings.trigger_id = o.first_trigger_id + k;
      settings.at_host_ns = realtime_ns() + std::uint64_t(o.margin.count()) * 1'000'000ULL;
      settings.timeout = o.timeout;
      settings.planes = {polar::v1::PLANE_KIND_RAW};
      capture.trigger_id = settings.trigger_id;
      capture.at_host_ns = settings.at_host_ns;
      auto answers = asked.empty() ? std::vector<TriggerOutcome>{} : trigger_all(asked, settings, "record", kTransferMargin);
      for (std::size_t i = 0, next = 0; i < targets.size(); ++i)
        if (reachable[i] == Reachability::Refused) {
          outcomes[i].camera = manifest.cameras[i].serial;
          outcomes[i].error = "nothing listens at " + targets[i].control_endpoint + " (is polard running?)";
        } else {
          outcomes[i] = std::move(answers[next++]);
        }
    }

    for (std::size_t i = 0; i < targets.size() && !failed; ++i) {
      auto &out = outcomes[i];
      const std::string &endpoint = targets[i].control_endpoint;
      auto &camera = manifest.cameras[i];
      auto miss = [&](const std::string &error) {
        // A daemon that cannot say its serial now is still the camera it was.
        const std::string name = out.camera.empty() || out.camera == endpoint ? camera.serial : out.camera;
        capture.missed.push_back({name, endpoint, error});
      };
      if (!out.reply) {
        miss(out.error);
        continue;
      }
      const auto &h = out.reply->reply.snapshot().header();
      const int raw_at = raw_plane_index(h);
      if (raw_at < 0 || std::size_t(raw_at) >= out.reply->planes.size()) {
        miss("polard's reply carries no raw plane");
        continue;
      }
      auto codes = raw_codes(h, h.planes(raw_at), out.reply->planes[std::size_t(raw_at)]);
      if (!codes.ok()) {
        miss(codes.message());
        continue;
      }
      CameraFile &file = files[i];
      if (!file.recorder) {
        file.info = recording_info(h, *codes, "polarctl record --trigger", o.compression);
        std::string name = camera_directory_name(out.camera) + ".h5";
        for (int n = 2; names_taken.count(name); ++n)
          name = camera_directory_name(out.camera) + "-" + std::to_string(n) + ".h5";
        auto writer = rec::RecordingWriter::create((fs::path(o.dir) / name).string(), file.info);
        if (!writer.ok()) {
          std::cerr << (o.progress ? "\n" : "") << "polarctl record: " << writer.message() << "\n";
          failed = true;
          break;
        }
        names_taken.insert(name);
        file.recorder = rec::FrameRecorder::start(std::move(*writer), kQueueFrames);
        camera.file = name;
        camera.serial = out.camera;
      } else if (codes->width != file.info.width || codes->height != file.info.height ||
                 codes->bits != file.info.pixel_bits || h.pixel_format() != file.info.pixel_format) {
        miss("the frame is " + h.pixel_format() + " " + std::to_string(codes->width) + "x" +
             std::to_string(codes->height) + " but " + camera.file + " holds " + file.info.pixel_format + " " +
             std::to_string(file.info.width) + "x" + std::to_string(file.info.height));
        continue;
      }
      if (!file.recorder->offer(frame_record(h), std::move(codes->codes))) {
        if (file.recorder->stats().failed()) {
          std::cerr << (o.progress ? "\n" : "") << "polarctl record: writing " << camera.file << " failed\n";
          failed = true;
          break;
        }
        miss("the writer of " + camera.file + " fell behind (its queue was full); the frame is counted as lost there");
        continue;
      }
      capture.cameras.push_back(captured_camera(h, endpoint, camera.file));
    }
    for (const auto &m : capture.missed)
      std::cerr << (o.progress ? "\n" : "") << "polarctl record: camera " << camera_text(m) << " missed trigger "
                << capture.trigger_id << " (capture " << k + 1 << " of " << o.captures << "): " << m.error << "\n";
    missed_captures += capture.missed.empty() ? 0 : 1;
    manifest.captures.push_back(std::move(capture));
    if (o.progress) {
      std::fprintf(stderr, "\rrecording: %llu/%llu captures, %llu with a miss   ",
                   static_cast<unsigned long long>(k + 1), static_cast<unsigned long long>(o.captures),
                   static_cast<unsigned long long>(missed_captures));
      std::fflush(stderr);
    }
    if (k + 1 < o.captures && !failed && stop.sleep_until(std::max(started + o.interval, clock::now()))) {
      manifest.interrupted = true;
      break;
    }
  }
  if (o.progress)
    std::fputc('\n', stderr);

  // Every file closed whole: each holds the frames of the captures made.
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!files[i].recorder)
      continue;
    const auto finished = files[i].recorder->finish(true);
    manifest.cameras[i].frames = files[i].recorder->stats().written;
    if (!finished.ok()) {
      std::cerr << "polarctl record: writing " << manifest.cameras[i].file << " stopped: " << finished.message()
                << "\n";
      failed = true;
    }
  }
  const std::string manifest_path = (fs::path(o.dir) / "manifest.json").string();
  const std::string text = record_manifest_json(manifest);
  if (auto s = polar::write_file_atomically(
          manifest_path, std::span(reinterpret_cast<const std::uint8_t *>(text.data()), text.size()));
      !s.ok()) {
    std::cerr << "polarctl record: " << s.message() << "\n";
    failed = true;
  }
  for (const auto &c : manifest.cameras)
    std::cout << "camera " << c.serial << ": " << c.frames << " frame(s) -> "
              << (c.file.empty() ? std::string("no file") : (fs::path(o.dir) / c.file).string()) << "\n";
  std::cout << "recorded " << manifest.captures.size() << " of " << o.captures << " synchronised capture(s) of "
            << targets.size() << " camera(s), " << missed_captures << " with a miss -> " << manifest_path << "\n";
  if (manifest.interrupted)
    std::cerr << "polarctl record: stopped by a signal after " << manifest.captures.size() << " of " << o.captures
              << " captures; every file is closed\n";
  return failed || manifest.interrupted || missed_captures > 0 ? 1 : 0;
}

} // namespace polarctl

#include "synchronised_snapshot.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "camera_directory.h"
#include "capture_manifest.h"
#include "core/staged_files.h"
#include "endpoint_probe.h"
#include "snapshot_reply_files.h"
#include "trigger_time.h"

namespace polarctl {
namespace {

// polard answers by the trigger's deadline (the frame, or TIMEOUT), but a full-frame reply is
// ~100 MB of planes: on a loaded machine serialising and moving it takes seconds (as snapshot).
constexpr auto kTransferMargin = std::chrono::seconds(15);

// What a daemon that did not deliver is called: --serial, else what its status says, else its
// endpoint.
std::string missed_camera_name(const DaemonTarget &target) {
  if (!target.serial.empty())
    return target.serial;
  auto status = exchange(target.control_endpoint, status_request("snapshot"),
                         std::min(target.timeout, std::chrono::milliseconds(1000)), target.curve_client());
  if (status.ok() && status->reply.has_status() && !status->reply.status().camera().serial().empty())
    return status->reply.status().camera().serial();
  return target.control_endpoint;
}

TriggerOutcome ask_one(const DaemonTarget &target, const TriggerSettings &settings, std::string_view command,
                       std::chrono::milliseconds transfer) {
  TriggerOutcome out;
  const auto wait = trigger_reply_wait(settings, realtime_ns(), transfer);
  auto reply = exchange(target.control_endpoint, trigger_request(command, settings), wait, target.curve_client());
  if (!reply.ok()) {
    out.error = reply.message();
  } else if (reply->reply.has_error()) {
    const std::string prefix = "polarctl " + std::string(command) + ": ";
    out.error = refusal_text(reply->reply, command, target.control_endpoint).substr(prefix.size());
  } else if (!reply->reply.has_snapshot()) {
    out.error = "polard's reply to the trigger is not a snapshot";
  } else if (auto mismatch = trigger_mismatch(reply->reply.snapshot().header(), settings.trigger_id);
             !mismatch.empty()) {
    out.error = mismatch;
  } else {
    out.camera = reply->reply.snapshot().header().camera_serial();
    out.reply = std::move(*reply);
    if (out.camera.empty())
      out.camera = target.serial.empty() ? target.control_endpoint : target.serial;
    return out;
  }
  out.camera = missed_camera_name(target);
  return out;
}

// Each target's function result, run on one thread per target.
template <typename Result, typename F>
std::vector<Result> on_each(const std::vector<DaemonTarget> &targets, F f) {
  std::vector<Result> results(targets.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < targets.size(); ++i)
    threads.emplace_back([&, i] { results[i] = f(targets[i]); });
  for (auto &t : threads)
    t.join();
  return results;
}

} // namespace

std::vector<TriggerOutcome> trigger_all(const std::vector<DaemonTarget> &targets, const TriggerSettings &settings,
                                        std::string_view command, std::chrono::milliseconds transfer) {
  return on_each<TriggerOutcome>(
      targets, [&](const DaemonTarget &target) { return ask_one(target, settings, command, transfer); });
}

int triggered_snapshot(const DaemonTarget &target, TriggerSettings settings, const std::string &dir) {
  settings.header_only = false;
  const auto wait = trigger_reply_wait(settings, realtime_ns(), kTransferMargin);
  auto reply = ask_daemon(target, trigger_request("snapshot", settings), "snapshot", wait);
  if (!reply)
    return 1;
  if (!reply->reply.has_snapshot()) {
    std::cerr << "polarctl snapshot: polard's reply to the trigger is not a snapshot\n";
    return 1;
  }
  const auto &header = reply->reply.snapshot().header();
  if (auto mismatch = trigger_mismatch(header, settings.trigger_id); !mismatch.empty()) {
    std::cerr << "polarctl snapshot: " << mismatch << "\n";
    return 1;
  }
  if (auto s = write_snapshot_files(header, reply->planes, dir); !s.ok()) {
    std::cerr << "polarctl snapshot: " << s.message() << "\n";
    return 1;
  }
  std::cout << trigger_line(header) << "\n"
            << "snapshot of frame " << header.frame_id() << " (" << header.roi().width() << "x"
            << header.roi().height() << " " << header.pixel_format() << ") -> " << dir << "\n";
  return 0;
}

int synchronised_snapshot(const std::vector<DaemonTarget> &targets, TriggerSettings settings,
                          std::chrono::milliseconds margin, const std::string &dir) {
  settings.header_only = false;
  // Nothing listening (polard not running, a wrong port) is a miss now, not after the wait.
  const auto reachable = on_each<Reachability>(
      targets, [](const DaemonTarget &target) { return probe_endpoint(target.control_endpoint); });
  std::vector<DaemonTarget> asked;
  for (std::size_t i = 0; i < targets.size(); ++i)
    if (reachable[i] != Reachability::Refused)
      asked.push_back(targets[i]);
  if (settings.at_host_ns == 0)
    settings.at_host_ns = realtime_ns() + std::uint64_t(margin.count()) * 1'000'000ULL;
  CaptureManifest manifest;
  manifest.trigger_id = settings.trigger_id;
  manifest.at_host_ns = settings.at_host_ns;
  auto answers = trigger_all(asked, settings, "snapshot", kTransferMargin);
  // Every target's outcome, in the order given.
  std::vector<TriggerOutcome> outcomes(targets.size());
  for (std::size_t i = 0, next = 0; i < targets.size(); ++i)
    if (reachable[i] == Reachability::Refused) {
      outcomes[i].camera = targets[i].serial.empty() ? targets[i].control_endpoint : targets[i].serial;
      outcomes[i].error = "nothing listens at " + targets[i].control_endpoint + " (is polard running?)";
    } else {
      outcomes[i] = std::move(answers[next++]);
    }

  // The cameras' files, every one staged before any is renamed into place.
  std::vector<std::string> serials;
  for (const auto &o : outcomes)
    if (o.reply)
      serials.push_back(o.camera);
  const auto names = camera_directory_names(serials);
  std::vector<std::unique_ptr<polar::StagedFiles>> staged;
  std::error_code ec;
  std::size_t next_name = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    auto &o = outcomes[i];
    const std::string &endpoint = targets[i].control_endpoint;
    if (!o.reply) {
      manifest.missed.push_back({o.camera, endpoint, o.error});
      continue;
    }
    const std::string &name = names[next_name++];
    const auto &header = o.reply->reply.snapshot().header();
    auto files = snapshot_reply_files(header, o.reply->planes);
    if (!files.ok()) { // a malformed reply: this camera missed, the others go on
      manifest.missed.push_back({o.camera, endpoint, files.message()});
      continue;
    }
    const std::string camera_dir = (std::filesystem::path(dir) / name).string();
    std::filesystem::create_directories(camera_dir, ec);
    if (ec) {
      std::cerr << "polarctl snapshot: cannot create '" << camera_dir << "': " << ec.message() << "\n";
      return 1;
    }
    staged.push_back(std::make_unique<polar::StagedFiles>(camera_dir));
    if (auto s = stage_files(*staged.back(), *files); !s.ok()) {
      std::cerr << "polarctl snapshot: " << s.message() << "\n";
      return 1;
    }
    o.reply->planes.clear(); // the encoded files are all that is needed now
    manifest.cameras.push_back(captured_camera(header, endpoint, name));
  }
  const std::string manifest_path = (std::filesystem::path(dir) / "manifest.json").string();
  std::filesystem::create_directories(dir, ec);
  if (!ec)
    std::filesystem::remove(manifest_path, ec); // an older capture's: it would name these files
  if (ec) {
    std::cerr << "polarctl snapshot: '" << dir << "': " << ec.message() << "\n";
    return 1;
  }
  for (auto &s : staged)
    if (auto c = s->commit(); !c.ok()) {
      std::cerr << "polarctl snapshot: " << c.message() << "\n";
      return 1;
    }
  const std::string text = manifest_json(manifest);
  if (auto s = polar::write_file_atomically(
          manifest_path, std::span(reinterpret_cast<const std::uint8_t *>(text.data()), text.size()));
      !s.ok()) {
    std::cerr << "polarctl snapshot: " << s.message() << "\n";
    return 1;
  }
  for (const auto &c : manifest.cameras)
    std::cout << "camera " << c.serial << ": frame " << c.frame_id << " -> " << (std::filesystem::path(dir) / c.directory).string()
              << "\n";
  for (const auto &m : manifest.missed)
    std::cerr << "polarctl snapshot: camera " << (m.camera == m.endpoint ? "at " + m.endpoint : m.camera + " (" + m.endpoint + ")")
              << " missed trigger " << manifest.trigger_id << ": " << m.error << "\n";
  const auto spread = timestamp_spread(manifest.cameras);
  std::cout << "trigger " << manifest.trigger_id << " at " << utc_text(manifest.at_host_ns) << ": "
            << manifest.cameras.size() << " of " << targets.size() << " cameras, spread "
            << (spread.max_difference_ns ? std::to_string(*spread.max_difference_ns) : "-") << " ns ("
            << spread.basis << ") -> " << manifest_path << "\n";
  return manifest.missed.empty() ? 0 : 1;
}

} // namespace polarctl

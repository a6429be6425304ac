#include "recording_replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "capture_settings.h"
#include "core/sensor_codes.h"
#include "recording/recording_file.h"

namespace polar::fake_camera {
namespace {

constexpr double kMinFps = 1.0, kMaxFps = 1000.0; // the XML's AcquisitionFrameRate range

std::string with_file(const std::string &path, const std::string &what) {
  return "option --replay: recording '" + path + "': " + what;
}

std::string text(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.')
    s.pop_back();
  return s;
}

} // namespace

Result<std::unique_ptr<RecordingReplay>> RecordingReplay::open(const std::string &path, bool loop, int read_ahead) {
  auto reader = recording::RecordingReader::open(path);
  if (!reader)
    return Status::error(with_file(path, reader.message()));
  const recording::RecordingInfo &ri = (*reader)->info();
  ReplayInfo info;
  info.path = path;
  info.frames = (*reader)->frames();
  info.complete = (*reader)->complete();
  info.width = ri.width;
  info.height = ri.height;
  info.pixel_format = ri.pixel_format;
  info.camera = ri.camera_vendor + " " + ri.camera_model + " " + ri.camera_serial;

  const auto code = pixel_format_code(ri.pixel_format);
  if (!code)
    return Status::error(with_file(path, "pixel_format '" + ri.pixel_format +
                                             "' is not one the fake camera serves; accepted: " +
                                             pixel_format_code_names()));
  auto format = find_pixel_format(ri.pixel_format);
  if (!format)
    return Status::error(with_file(path, format.message()));
  if ((*format)->bits != ri.pixel_bits)
    return Status::error(with_file(path, "pixel_bits " + std::to_string(ri.pixel_bits) + " does not match its pixel_format " +
                                             ri.pixel_format + " (" + std::to_string((*format)->bits) + " bits)"));
  info.pixel_format_code = *code;
  info.format = *format;
  if (ri.width < 16 || ri.width % 4 != 0 || ri.height < 2 || ri.height % 2 != 0)
    return Status::error(with_file(path, "size " + std::to_string(ri.width) + "x" + std::to_string(ri.height) +
                                             " cannot be served; accepted: width a multiple of 4, at least 16, "
                                             "height a multiple of 2, at least 2 (GenICam Width/Height increments)"));
  if (info.frames == 0)
    return Status::error(with_file(path, "has no complete frame to replay"));

  // The first and last records: the phase and settings shown, and the recorded rate. The
  // others only for a change of phase (a camera serves one phase; frames stay as recorded).
  auto first = (*reader)->record(0);
  if (!first)
    return Status::error(with_file(path, first.message()));
  info.phase = first->phase;
  info.exposure_us = first->exposure_us;
  info.gain_db = first->gain_db;
  std::uint64_t last_timestamp = first->host_timestamp_ns;
  for (std::uint64_t i = 1; i < info.frames; ++i) {
    auto r = (*reader)->record(i);
    if (!r)
      return Status::error(with_file(path, r.message()));
    info.phase_varies |= !(r->phase == info.phase);
    last_timestamp = r->host_timestamp_ns;
  }
  if (info.frames >= 2 && last_timestamp > first->host_timestamp_ns)
    info.recorded_fps = double(info.frames - 1) / (double(last_timestamp - first->host_timestamp_ns) * 1e-9);

  return std::unique_ptr<RecordingReplay>(
      new RecordingReplay(std::move(*reader), std::move(info), loop, std::max(read_ahead, 1)));
}

RecordingReplay::RecordingReplay(std::unique_ptr<recording::RecordingReader> reader, ReplayInfo info, bool loop,
                                 int read_ahead)
    : reader_(std::move(reader)), info_(std::move(info)), loop_(loop), read_ahead_(std::size_t(read_ahead)) {
  worker_ = std::thread([this] { worker_loop(); });
}

RecordingReplay::~RecordingReplay() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

std::optional<std::uint64_t> RecordingReplay::recorded_frame(std::uint64_t index) const {
  if (loop_)
    return index % info_.frames;
  if (index < info_.frames)
    return index;
  return std::nullopt;
}

std::uint64_t RecordingReplay::after(std::uint64_t frame) const {
  if (loop_)
    return (frame + 1) % info_.frames;
  return std::min(frame + 1, info_.frames);
}

double RecordingReplay::last_read_ms() const {
  std::lock_guard lock(mutex_);
  return last_read_ms_;
}

std::uint64_t RecordingReplay::waits() const {
  std::lock_guard lock(mutex_);
  return waits_;
}

Status RecordingReplay::read(std::uint64_t frame, std::vector<std::uint8_t> &bytes) {
  const auto start = std::chrono::steady_clock::now();
  if (Status st = reader_->read_codes(frame, codes_); !st)
    return Status::error("replay of '" + info_.path + "', frame " + std::to_string(frame) + ": " + st.message());
  const std::size_t pixels = std::size_t(info_.width) * std::size_t(info_.height);
  if (codes_.size() != pixels)
    return Status::error("replay of '" + info_.path + "', frame " + std::to_string(frame) + ": " +
                         std::to_string(codes_.size()) + " codes, expected " + std::to_string(pixels));
  // Exact for every format; a code above 2^bits - 1 (a hostile file) is an error naming it.
  if (Status st = encode_codes(*info_.format, codes_, info_.width, info_.height, bytes); !st)
    return Status::error("replay of '" + info_.path + "', frame " + std::to_string(frame) + ": " + st.message());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::lock_guard lock(mutex_);
  last_read_ms_ = ms;
  return {};
}

void RecordingReplay::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || (ready_.size() < read_ahead_ && next_read_ < info_.frames); });
    if (stop_)
      return;
    const std::uint64_t frame = next_read_;
    const std::uint64_t generation = generation_;
    std::vector<std::uint8_t> bytes;
    if (!spare_.empty()) {
      bytes.swap(spare_.back());
      spare_.pop_back();
    }
    reading_ = true;
    reading_frame_ = frame;
    reading_generation_ = generation;
    lock.unlock();
    Status st = read(frame, bytes);
    lock.lock();
    reading_ = false;
    if (generation == generation_) {
      ready_.push_back(Slot{frame, std::move(st), std::move(bytes)});
      next_read_ = after(frame);
    } else {
      spare_.push_back(std::move(bytes)); // a jump made this read useless
    }
    changed_.notify_all();
  }
}

Status RecordingReplay::take(std::uint64_t frame, std::vector<std::uint8_t> &out) {
  if (frame >= info_.frames)
    return Status::error("replay of '" + info_.path + "': frame " + std::to_string(frame) + " is past its last frame " +
                         std::to_string(info_.frames - 1));
  std::unique_lock lock(mutex_);
  const auto queued = [&] {
    return std::any_of(ready_.begin(), ready_.end(), [&](const Slot &s) { return s.frame == frame; });
  };
  if (!queued() && !(reading_ && reading_frame_ == frame && reading_generation_ == generation_)) {
    // Not read ahead (the first frame, a jump): start reading from it now.
    for (auto &s : ready_)
      spare_.push_back(std::move(s.bytes));
    ready_.clear();
    next_read_ = frame;
    ++generation_;
    changed_.notify_all();
  }
  if (!queued())
    ++waits_;
  changed_.wait(lock, [&] { return stop_ || queued(); });
  if (stop_)
    return Status::error("replay of '" + info_.path + "' stopped");
  // Frames read ahead of a jump backwards, or skipped: no longer wanted.
  while (ready_.front().frame != frame) {
    spare_.push_back(std::move(ready_.front().bytes));
    ready_.pop_front();
  }
  Slot &slot = ready_.front();
  out.swap(slot.bytes);
  Status st = std::move(slot.status);
  spare_.push_back(std::move(slot.bytes)); // the caller's previous buffer, for reuse
  ready_.pop_front();
  changed_.notify_all();
  return st;
}

Status fit_options_to_replay(FakeCameraOptions &o, const ReplayInfo &info) {
  const std::string recorded = std::to_string(info.width) + "x" + std::to_string(info.height) + " " +
                               info.pixel_format;
  if (o.window_given && (o.width != info.width || o.height != info.height))
    return Status::error("options --width " + std::to_string(o.width) + " --height " + std::to_string(o.height) +
                         " differ from the replayed recording's " + recorded +
                         "; a replay serves the recorded window (leave them out)");
  if (o.pixel_format_given && o.pixel_format != info.pixel_format)
    return Status::error("option --pixel-format " + o.pixel_format + " differs from the replayed recording's " +
                         recorded + "; a replay serves the recorded format (leave it out)");
  if (o.offset_given)
    return Status::error("options --offset-x/--offset-y: a replay sets the offsets to the recorded mosaic phase (" +
                         info.phase.name() + "); leave them out");
  o.width = info.width;
  o.height = info.height;
  o.pixel_format = info.pixel_format;
  o.offset_x = info.phase.dx;
  o.offset_y = info.phase.dy;
  if (o.fps_given)
    return {};
  if (info.recorded_fps) {
    o.fps = std::clamp(*info.recorded_fps, kMinFps, kMaxFps);
  } else if (o.replay_rate_recorded) {
    return Status::error("option --replay-rate recorded: recording '" + info.path +
                         "' has no recorded rate (fewer than two frames, or host timestamps that do not increase); "
                         "give --fps F instead");
  }
  return {};
}

std::string describe_replay(const ReplayInfo &info, const FakeCameraOptions &o) {
  std::string s = "replaying " + info.path + ": " + std::to_string(info.frames) + " frames " +
                  std::to_string(info.width) + "x" + std::to_string(info.height) + " " + info.pixel_format +
                  ", phase " + info.phase.name() + ", " + (o.replay_once ? "once" : "in a loop") + " at " +
                  text(o.fps) + " fps";
  if (o.fps_given)
    s += " (--fps)";
  else if (info.recorded_fps)
    s += " (the recorded rate" + std::string(*info.recorded_fps == o.fps ? "" : ", clamped to [1, 1000]") + ")";
  else
    s += " (no recorded rate: the default)";
  s += "; recorded from " + info.camera;
  if (!info.complete)
    s += "; the recording is incomplete (its writer did not close it)";
  if (info.phase_varies)
    s += "; later frames were recorded with another mosaic phase, served as phase " + info.phase.name();
  return s;
}

} // namespace polar::fake_camera

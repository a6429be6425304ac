#include "pipeline/frame_recording.h"

#include <algorithm>
#include <ctime>
#include <future>
#include <sys/stat.h>
#include <utility>

#include "config/config_checks.h"
#include "core/log.h"
#include "core/sensor_codes.h"

namespace polar {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kEndPoll = std::chrono::milliseconds(50);
constexpr auto kCountersSettle = std::chrono::milliseconds(250);
constexpr auto kStopMargin = std::chrono::milliseconds(500); // answer a stop this long before its deadline

control::ControlError refusal(v1::ErrorCode code, std::string message, std::string field) {
  return control::ControlError{code, std::move(message), std::move(field)};
}

// Frames lost before the tap saw them (incomplete, timed out, of the wrong size, never
// arrived, refused from the worker, dropped inside the camera worker): a recording's upstream
// losses. (The drops of polard's own queue come after the tap: the recording has those frames.)
std::uint64_t upstream_losses(const camera::CameraCounters &c) {
  return c.frames_incomplete + c.frames_timeout + c.frames_mismatch + c.frames_other + c.frames_missing +
         c.frames_rejected + c.frames_dropped_before_queue;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

} // namespace

struct FrameRecording::Session {
  std::string path, compression;
  camera::FrameGeometry geometry;
  std::unique_ptr<recording::FrameRecorder> recorder;
  std::uint64_t max_frames = 0;
  double max_seconds = 0;
  Clock::time_point started, ended;
  std::uint64_t upstream_seen = 0; // end thread only

  // The camera's delivery thread writes these; others read them.
  std::atomic<std::uint64_t> offered{0}, first_sequence{0}, last_sequence{0}, pending_lost{0};
  std::atomic<bool> reached_max{false}, halted{false};
  std::mutex tap_error_mutex; // never held with mutex_ wanted (the tap's own)
  std::string tap_error;

  // Under FrameRecording::mutex_.
  bool active = true, stop_requested = false, shutdown = false;
  std::string ended_by, error;
  std::vector<control::Completion<v1::StopRecordingReply>> stops;
  bool finished = false;
  recording::FrameRecorder::Stats final_stats;
};

FrameRecording::FrameRecording(camera::CameraSupervisor &camera, RecordConfig config, std::string config_text)
    : camera_(camera), config_(std::move(config)), config_text_(std::move(config_text)) {}

FrameRecording::~FrameRecording() { shutdown(); }

void FrameRecording::reconfigure(RecordConfig config, std::string config_text) {
  std::lock_guard lock(mutex_);
  config_ = std::move(config);
  config_text_ = std::move(config_text);
}

void FrameRecording::join_finished() {
  if (end_thread_.joinable())
    end_thread_.join();
}

control::ControlResult<v1::StartRecordingReply> FrameRecording::start(const v1::StartRecordingRequest &request) {
  std::lock_guard lock(mutex_);
  if (session_ && session_->active)
    return refusal(v1::ERROR_CODE_BUSY,
                   "a recording is running (" + session_->path +
                       "); one at a time: stop it first (polarctl record --on-daemon --stop)",
                   "start_recording");
  join_finished(); // the last one's end thread has answered everything once active is false
  if (config_.directory.empty())
    return refusal(v1::ERROR_CODE_UNAVAILABLE,
                   "[record] directory is not set in polard's config: polard writes recordings only there; set it "
                   "(an existing directory polard may write to) and reload",
                   "record.directory");
  if (auto s = check_record_directory(config_.directory); !s.ok())
    return refusal(v1::ERROR_CODE_UNAVAILABLE, s.message(), "record.directory");
  const std::string compression_text = request.compression().empty() ? config_.compression : request.compression();
  auto compression = recording::Compression::parse(compression_text);
  if (!compression.ok())
    return refusal(v1::ERROR_CODE_INVALID_VALUE, "start_recording.compression: " + compression.message(),
                   "start_recording.compression");
  const camera::CameraStatus cam = camera_.status();
  if (cam.state != camera::CameraState::Streaming || !cam.geometry || !cam.geometry->format)
    return refusal(v1::ERROR_CODE_UNAVAILABLE,
                   cam.state != camera::CameraState::Streaming
                       ? "the camera is not streaming (state " + std::string(camera::camera_state_name(cam.state)) +
                             "): a recording takes its size and pixel format from the camera's frames; retry once "
                             "it streams"
                       : std::string("the camera's frame size and pixel format are not known yet (it has just "
                                     "started streaming); retry in a moment"),
                   "start_recording");
  const std::string path = config_.directory + (config_.directory.back() == '/' ? "" : "/") + request.name();
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0)
    return refusal(v1::ERROR_CODE_INVALID_VALUE,
                   "start_recording.name '" + request.name() + "': " + path +
                       " exists already; accepted: the name of a new file (recordings are never overwritten)",
                   "start_recording.name");

  const camera::FrameGeometry &g = *cam.geometry;
  recording::RecordingInfo info;
  info.source = "polard";
  info.created_utc = utc_now();
  if (cam.info) {
    info.camera_serial = cam.info->serial;
    info.camera_vendor = cam.info->vendor;
    info.camera_model = cam.info->model;
  }
  info.pixel_format = std::string(g.format->name);
  info.pixel_bits = g.format->bits;
  info.width = g.width;
  info.height = g.height;
  info.config = config_text_;
  info.compression = *compression;
  auto writer = recording::RecordingWriter::create(path, info);
  if (!writer.ok())
    return refusal(v1::ERROR_CODE_UNAVAILABLE, "cannot create the recording: " + writer.message(),
                   "start_recording.name");

  auto s = std::make_shared<Session>();
  s->path = path;
  s->compression = compression->name();
  s->geometry = g;
  s->max_frames = request.max_frames();
  s->max_seconds = request.max_seconds();
  s->started = Clock::now();
  s->upstream_seen = upstream_losses(cam.counters);
  s->recorder = recording::FrameRecorder::start(std::move(*writer), std::size_t(config_.queue_frames));
  session_ = s;
  // The session outlives the tap: the end thread clears it before letting go of `s`.
  camera_.frame_tap().set([this, raw = s.get()](const camera::RawFrame &f) { on_frame(*raw, f); });
  end_thread_ = std::thread([this, s] { run_end(s); });
  log_info("record", "recording " + std::to_string(g.width) + "x" + std::to_string(g.height) + " " + info.pixel_format +
                         " to " + path + " (" + s->compression + ", queue " + std::to_string(config_.queue_frames) +
                         " frames)");
  v1::StartRecordingReply reply;
  *reply.mutable_recording() = status_of(*s);
  return reply;
}

void FrameRecording::on_frame(Session &s, const camera::RawFrame &frame) {
  if (s.reached_max.load(std::memory_order_relaxed) || s.halted.load(std::memory_order_relaxed))
    return;
  auto halt = [&](std::string why) {
    {
      std::lock_guard lock(s.tap_error_mutex);
      s.tap_error = std::move(why);
    }
    s.halted = true;
  };
  const auto &g = frame.geometry;
  if (g.width != s.geometry.width || g.height != s.geometry.height || g.format != s.geometry.format)
    return halt("the camera's frames changed to " + std::to_string(g.width) + "x" + std::to_string(g.height) + " " +
                (g.format ? std::string(g.format->name) : std::string("?")) + " (the recording is " +
                std::to_string(s.geometry.width) + "x" + std::to_string(s.geometry.height) + " " +
                std::string(s.geometry.format->name) + ")");
  std::vector<std::uint16_t> codes = s.recorder->spare_codes();
  if (auto d = decode_codes(*g.format, frame.data, g.width, g.height, codes); !d.ok())
    return halt("frame " + std::to_string(frame.frame_id) + ": " + d.message());

  recording::FrameRecord record;
  record.frame_id = frame.frame_id;
  record.sequence = frame.sequence;
  record.session = frame.session;
  record.timestamp_ns = frame.timestamp_ns;
  record.host_timestamp_ns = frame.host_timestamp_ns;
  record.exposure_us = frame.exposure_us;
  record.gain_db = frame.gain_db;
  record.phase = g.phase;
  // The tap sees every frame the supervisor delivers, so its sequence has no gaps; one here
  // would be a frame lost inside polard, and is written as such.
  const std::uint64_t last = s.last_sequence.load(std::memory_order_relaxed);
  std::uint64_t lost = s.pending_lost.exchange(0);
  if (last != 0 && frame.sequence > last + 1) {
    s.recorder->note_loss({last, frame.sequence - last - 1, recording::LossCause::SequenceGap});
    lost += frame.sequence - last - 1;
  }
  record.lost_before = lost;
  s.recorder->offer(record, std::move(codes)); // a full queue is counted and written by the recorder
  s.last_sequence = frame.sequence;
  if (s.first_sequence.load(std::memory_order_relaxed) == 0)
    s.first_sequence = frame.sequence;
  const std::uint64_t n = ++s.offered;
  if (s.max_frames != 0 && n >= s.max_frames) {
    s.reached_max = true;
    wake_.notify_all();
  }
}

void FrameRecording::run_end(std::shared_ptr<Session> s) {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (s->stop_requested)
      s->ended_by = "stopped";
    else if (s->shutdown)
      s->ended_by = "shutdown";
    else if (s->reached_max)
      s->ended_by = "max_frames";
    else if (s->halted) {
      std::lock_guard tap_lock(s->tap_error_mutex);
      s->ended_by = "error";
      s->error = s->tap_error;
    } else if (s->max_seconds > 0 &&
               std::chrono::duration<double>(Clock::now() - s->started).count() >= s->max_seconds)
      s->ended_by = "max_seconds";
    else if (auto st = s->recorder->stats(); st.failed()) {
      s->ended_by = "error";
      s->error = st.first_error;
    }
    if (!s->ended_by.empty())
      break;
    // Frames the camera lost meanwhile are this recording's too: a loss row after the last
    // offered frame, and the next frame's lost_before.
    lock.unlock();
    const std::uint64_t upstream = upstream_losses(camera_.status().counters);
    if (upstream > s->upstream_seen) {
      const std::uint64_t n = upstream - s->upstream_seen;
      s->recorder->note_loss({s->last_sequence.load(), n, recording::LossCause::SequenceGap});
      s->pending_lost += n;
    }
    s->upstream_seen = std::max(s->upstream_seen, upstream);
    lock.lock();
    wake_.wait_for(lock, kEndPoll);
  }
  lock.unlock();
  camera_.frame_tap().clear(); // no call of on_frame runs after this
  // The camera worker reports its counters every 200 ms: losses up to the last frame are
  // written as a last row once they have had time to arrive.
  std::this_thread::sleep_for(kCountersSettle);
  if (const std::uint64_t upstream = upstream_losses(camera_.status().counters); upstream > s->upstream_seen)
    s->recorder->note_loss({s->last_sequence.load(), upstream - s->upstream_seen, recording::LossCause::SequenceGap});
  const bool complete = s->ended_by != "error";
  // Writing what is queued can outlast a stop request's timeout (a slow disk, deflate): the
  // stops are answered shortly before their deadline with the figures so far (active, ended_by
  // set; polarctl then waits in status for the end), else with the final ones.
  auto closing = std::async(std::launch::async, [&] { return s->recorder->finish(complete); });
  while (closing.wait_for(kEndPoll) != std::future_status::ready) {
    std::vector<control::Completion<v1::StopRecordingReply>> due;
    v1::RecordingStatus so_far;
    lock.lock();
    const auto now = Clock::now();
    for (auto it = s->stops.begin(); it != s->stops.end();) {
      if (it->deadline() - kStopMargin <= now) {
        due.push_back(std::move(*it));
        it = s->stops.erase(it);
      } else {
        ++it;
      }
    }
    if (!due.empty()) {
      so_far = status_of(*s);
      so_far.set_ended_by(s->ended_by); // still active: the queued frames are being written
    }
    lock.unlock();
    for (auto &done : due) {
      v1::StopRecordingReply reply;
      *reply.mutable_recording() = so_far;
      done(std::move(reply));
    }
  }
  const Status finished = closing.get();
  const auto stats = s->recorder->stats();

  lock.lock();
  s->final_stats = stats;
  s->finished = true;
  s->ended = Clock::now();
  if (!finished.ok() && s->error.empty())
    s->error = finished.message();
  s->active = false;
  auto stops = std::move(s->stops);
  const v1::RecordingStatus final_status = status_of(*s);
  lock.unlock();

  const std::string figures = std::to_string(stats.written) + " frames written, " + std::to_string(stats.lost) +
                              " lost (" + s->ended_by + ")";
  if (s->error.empty())
    log_info("record", s->path + ": " + figures);
  else
    log_error("record", s->path + ": " + figures + ": " + s->error);
  for (auto &done : stops) {
    v1::StopRecordingReply reply;
    *reply.mutable_recording() = final_status;
    done(std::move(reply));
  }
}

void FrameRecording::stop(control::Completion<v1::StopRecordingReply> done) {
  std::lock_guard lock(mutex_);
  if (!session_ || !session_->active)
    return done(refusal(v1::ERROR_CODE_UNAVAILABLE,
                        session_ ? "no recording is running (the last one, " + session_->path + ", ended: " +
                                       session_->ended_by + ")"
                                 : std::string("no recording is running"),
                        "stop_recording"));
  session_->stop_requested = true;
  session_->stops.push_back(std::move(done));
  wake_.notify_all();
}

v1::RecordingStatus FrameRecording::status_of(const Session &s) const {
  const auto st = s.finished ? s.final_stats : s.recorder->stats();
  v1::RecordingStatus r;
  r.set_active(s.active);
  r.set_file(s.path);
  r.set_frames_written(st.written);
  r.set_frames_lost(st.lost);
  r.set_queue_depth(std::uint32_t(st.queue_depth));
  r.set_queue_capacity(std::uint32_t(st.capacity));
  r.set_bytes_written(st.bytes);
  r.set_write_ms_p50(st.write_ms_median);
  r.set_seconds(std::chrono::duration<double>((s.finished ? s.ended : Clock::now()) - s.started).count());
  r.set_compression(s.compression);
  r.set_max_frames(s.max_frames);
  r.set_max_seconds(s.max_seconds);
  r.set_ended_by(s.active ? std::string() : s.ended_by);
  r.set_error(!s.error.empty() ? s.error : st.first_error);
  r.set_first_sequence(s.first_sequence.load());
  return r;
}

std::optional<v1::RecordingStatus> FrameRecording::status() const {
  std::lock_guard lock(mutex_);
  if (!session_)
    return std::nullopt;
  return status_of(*session_);
}

void FrameRecording::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (session_ && session_->active)
      session_->shutdown = true;
  }
  wake_.notify_all();
  join_finished();
}

} // namespace polar

#include "camera/camera_runner.h"

#include <pthread.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

#include "camera/feature_settings.h"
#include "core/clock.h"

namespace polar::camera {
namespace {

using Clock = std::chrono::steady_clock;

// Open errors put their stable summary before "; " (see AravisCamera::open).
std::string summary_of(const std::string &message) { return message.substr(0, message.find("; ")); }

void name_this_thread(const char *name) { pthread_setname_np(pthread_self(), name); }

} // namespace

// Sessions waiting to be destroyed, shared with the teardown thread (which may outlive
// the supervisor when stop() gives up waiting, see stop()).
struct CameraRunner::Teardown {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::unique_ptr<AravisCamera>> pending;
  int in_progress = 0;
  bool stop = false;
  LogFn log;

  std::uint64_t count() {
    std::lock_guard lock(mutex);
    return pending.size() + std::uint64_t(in_progress);
  }

  static void run(std::shared_ptr<Teardown> self) {
    name_this_thread("polar-cam-down");
    std::unique_lock lock(self->mutex);
    for (;;) {
      self->changed.wait(lock, [&] { return self->stop || !self->pending.empty(); });
      if (self->pending.empty())
        return; // stop and nothing left
      std::unique_ptr<AravisCamera> camera = std::move(self->pending.front());
      self->pending.pop_front();
      ++self->in_progress;
      lock.unlock();
      const auto start = Clock::now();
      const std::string serial = camera->info().serial;
      camera.reset(); // may block for seconds on a vanished camera
      lock.lock();
      if (self->log) // emptied by a stop() that gave up waiting (its sink may be gone)
        self->log(LogLevel::Debug,
                  "camera '" + serial + "': session released in " + seconds_text(seconds_between(start, Clock::now())));
      --self->in_progress;
      self->changed.notify_all();
    }
  }
};

CameraRunner::CameraRunner(CameraConfig config, SupervisorOptions options)
    : serial_(config.serial), config_(std::move(config)), options_(std::move(options)),
      log_(log_or_default(options_.log)), session_(options_.on_state_change, log_),
      queue_(options_.queue_capacity, options_.drop_policy),
      backoff_(options_.initial_backoff, std::chrono::duration<double>(config_.reconnect_max_backoff_s)),
      requests_(serial_, options_.max_pending_requests,
                FeatureRequestHooks{
                    .set = [this](const FeatureSpec &spec, const FeatureValue &value,
                                  const FeatureDone &done) { do_set_feature(spec, value, done); },
                    .not_connected_message = [this] { return not_connected_message(); },
                    // Taking mutex_ orders the wake-up after a waiter's check of pending().
                    .wake =
                        [this] {
                          { std::lock_guard lock(mutex_); }
                          wake_.notify_all();
                        },
                }) {}

CameraRunner::~CameraRunner() { stop(); }

void CameraRunner::start() {
  std::lock_guard lock(mutex_);
  if (thread_.joinable() || stop_requested_)
    return;
  teardown_ = std::make_shared<Teardown>();
  teardown_->log = log_;
  teardown_thread_ = std::thread(&Teardown::run, teardown_);
  thread_ = std::thread([this] { run(); });
  requests_.open();
}

void CameraRunner::stop() {
  requests_.close(); // before the loop ends: what it has not served then is answered below
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable())
    thread_.join();
  queue_.close();
  if (!teardown_thread_.joinable())
    return;
  std::unique_lock lock(teardown_->mutex);
  teardown_->stop = true;
  teardown_->changed.notify_all();
  const bool done = teardown_->changed.wait_for(
      lock, options_.teardown_grace, [&] { return teardown_->pending.empty() && teardown_->in_progress == 0; });
  if (!done)
    teardown_->log = nullptr;
  lock.unlock();
  if (done) {
    teardown_thread_.join();
  } else {
    // A vanished camera can block its release for long; the daemon must still stop in time.
    log_(LogLevel::Warning, "camera '" + serial_ + "': releasing a lost camera is still blocked after " +
                                seconds_text(std::chrono::duration<double>(options_.teardown_grace).count()) +
                                "; leaving it to process exit");
    teardown_thread_.detach();
  }
}

CameraStatus CameraRunner::status() const {
  std::lock_guard lock(mutex_);
  CameraStatus s = session_status_;
  s.state = session_.state();
  s.state_seconds = seconds_between(session_.since(), Clock::now());
  s.counters = counters_;
  s.counters.frames_dropped = queue_.dropped();
  s.counters.pending_teardowns = teardown_ ? teardown_->count() : 0;
  return s;
}

// ------------------------------------------------------------------ feature requests

std::string CameraRunner::not_connected_message() const {
  return "camera '" + serial_ + "' is not connected (state " + std::string(camera_state_name(session_.state())) + ")";
}

void CameraRunner::reconfigure(CameraConfig config) {
  config.serial = serial_; // CameraSupervisor::reconfigure logged a different one
  {
    std::lock_guard lock(mutex_);
    pending_config_ = std::move(config);
  }
  wake_.notify_all();
}

void CameraRunner::do_set_feature(const FeatureSpec &spec, const FeatureValue &value, const FeatureDone &done) {
  // Validate before stopping anything: a bad value must not interrupt the stream.
  FeatureResult<FeatureBounds> bounds = camera_->feature_bounds(spec);
  if (is_error(bounds))
    return done(error_of(bounds));
  if (FeatureResult<FeatureValue> checked = validate_feature_value(spec, value_of(bounds), value); is_error(checked))
    return done(checked);
  // A command (TriggerSoftware) changes no setting and may run once per frame: answered at
  // once, with nothing recorded or logged.
  if (spec.type == FeatureType::Command)
    return done(camera_->set_feature(spec, value));

  const bool restart = spec.geometry && camera_->streaming();
  if (restart) {
    camera_->stop_streaming();
    move_to(CameraState::Opened, "stopped to change " + std::string(spec.name));
  }
  FeatureResult<FeatureValue> result = camera_->set_feature(spec, value);
  publish_session_status();
  if (restart) {
    if (Status st = camera_->start_streaming(config_.buffers); !st) {
      done(result);
      note_failure(st.message(), true);
      lose(st.message());
      return;
    }
    last_good_ = Clock::now(); // the new stream gets the full lost_after_s for its first frame
    move_to(CameraState::Streaming, std::string(spec.name) + " changed");
  }
  if (!is_error(result)) {
    // A reconnect opens the camera as the client left it (camera/feature_settings.h).
    record_feature_set(config_, spec.name, value_of(result));
    log_(LogLevel::Info,
         "camera '" + serial_ + "': " + std::string(spec.name) + " set to " + feature_value_text(value_of(result)));
  }
  done(std::move(result));
}

// ------------------------------------------------------------------ the supervisor loop

void CameraRunner::move_to(CameraState to, std::string_view reason) {
  (void)session_.transition(to, reason); // illegal transitions are logged by the session
}

void CameraRunner::note_failure(const std::string &message, bool loss) {
  std::lock_guard lock(mutex_);
  session_status_.last_error = message;
  if (!loss)
    ++counters_.open_failures;
}

double CameraRunner::lost_after_seconds() const {
  double s = config_.lost_after_s;
  // A slow camera is not lost between two of its frames.
  if (camera_ && camera_->frame_rate() > 0)
    s = std::max(s, 3.0 / camera_->frame_rate());
  return s;
}

void CameraRunner::publish_session_status() {
  std::lock_guard lock(mutex_);
  session_status_.session = session_id_;
  if (!camera_)
    return;
  session_status_.info = camera_->info();
  session_status_.geometry = camera_->geometry();
  session_status_.exposure_us = camera_->exposure_us();
  session_status_.gain_db = camera_->gain_db();
  session_status_.frame_rate = camera_->frame_rate();
}

void CameraRunner::run() {
  name_this_thread("polar-camera");
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (stop_requested_)
        break;
    }
    switch (session_.state()) {
    case CameraState::Idle:
      try_open("starting");
      break;
    case CameraState::Reopening:
      try_open("reconnecting");
      break;
    case CameraState::Opened:
      start_stream();
      break;
    case CameraState::Streaming:
      pump();
      break;
    case CameraState::Lost:
      wait_before_retry();
      break;
    }
  }

  // Shutting down: release the camera (off this thread), answer what is left.
  if (camera_)
    hand_to_teardown(std::move(camera_));
  if (session_.state() != CameraState::Idle)
    move_to(CameraState::Idle, "stopped");
  requests_.serve(nullptr);
}

void CameraRunner::try_open(const char *why) {
  {
    std::lock_guard lock(mutex_);
    if (pending_config_) {
      config_ = std::move(*pending_config_);
      pending_config_.reset();
    }
  }
  Result<std::unique_ptr<AravisCamera>> opened = AravisCamera::open(config_, log_);
  if (!opened) {
    const std::string &message = opened.message();
    note_failure(message, false);
    report_attempt(summary_of(message), std::string(why) + " failed: " + message);
    move_to(CameraState::Lost, summary_of(message));
    return;
  }
  camera_ = std::move(*opened);
  ++session_id_;
  session_streamed_ = false;
  publish_session_status();
  const CameraInfo &info = camera_->info();
  const FrameGeometry &g = camera_->geometry();
  opened_description_ = info.vendor + " " + info.model + " (" + info.device_id + "), " + std::to_string(g.width) + "x" +
                        std::to_string(g.height) + "+" + std::to_string(g.offset_x) + "+" + std::to_string(g.offset_y) +
                        " " + std::string(g.format->name) + ", mosaic phase " + g.phase.name() +
                        (info.packet_size ? ", packet size " + std::to_string(info.packet_size) : "");
  // During an outage an open that leads nowhere would log a line per attempt; the first
  // frame's line says what was opened instead.
  log_(outage_ ? LogLevel::Debug : LogLevel::Info, "camera '" + serial_ + "' opened: " + opened_description_);
  move_to(CameraState::Opened, why);
}

void CameraRunner::start_stream() {
  if (Status st = camera_->start_streaming(config_.buffers); !st) {
    note_failure(st.message(), false);
    report_attempt(summary_of(st.message()), st.message());
    camera_->mark_lost();
    hand_to_teardown(std::move(camera_));
    move_to(CameraState::Lost, "cannot start streaming");
    return;
  }
  const auto now = Clock::now();
  last_good_ = last_stats_ = now;
  // The first PTP and temperature reads a quarter of a second into the session (pump()).
  last_ptp_ = now - std::chrono::milliseconds(750);
  last_temperature_ = now - std::chrono::milliseconds(4750);
  move_to(CameraState::Streaming, "acquisition started");
}

void CameraRunner::pump() {
  requests_.serve(camera_.get());
  if (session_.state() != CameraState::Streaming)
    return; // a request lost or reconfigured the camera
  bool reload_pending = false;
  {
    std::lock_guard lock(mutex_);
    reload_pending = pending_config_.has_value();
  }
  if (reload_pending) {
    reload();
    return;
  }

  // Feature requests wait while this thread waits for a buffer. A software trigger is one,
  // and cameras fired together must not wait up to a poll interval each: 1 ms then (a
  // thousand cheap wake-ups a second, in a mode where frames are rare anyway).
  const auto poll = config_.trigger.mode == TriggerMode::Software
                        ? std::min<std::chrono::microseconds>(options_.poll_interval, std::chrono::milliseconds(1))
                        : std::chrono::duration_cast<std::chrono::microseconds>(options_.poll_interval);
  const BufferOutcome outcome = camera_->next_buffer(spare_, poll);
  const auto now = Clock::now();
  if (outcome != BufferOutcome::None) {
    const std::uint64_t missing = frame_id_gaps_.next(camera_->last_buffer_frame_id(), session_id_,
                                                      seconds_between(last_buffer_, now), camera_->frame_rate());
    last_buffer_ = now;
    // Counted before the frame is queued, so a consumer that sees the frame sees it counted.
    std::lock_guard lock(mutex_);
    counters_.frames_missing += missing;
    switch (outcome) {
    case BufferOutcome::Good:
      ++counters_.frames_good;
      break;
    case BufferOutcome::Incomplete:
      ++counters_.frames_incomplete;
      break;
    case BufferOutcome::Timeout:
      ++counters_.frames_timeout;
      break;
    case BufferOutcome::Mismatch:
      ++counters_.frames_mismatch;
      break;
    case BufferOutcome::Other:
    case BufferOutcome::None:
      ++counters_.frames_other;
      break;
    }
  }
  if (outcome == BufferOutcome::Good) {
    last_good_ = now;
    if (!session_streamed_)
      first_frame_of_session(now);
    spare_.sequence = ++sequence_;
    spare_.session = session_id_;
    queue_.push(spare_); // drops are counted by the queue
  }

  if (seconds_between(last_stats_, now) >= 1.0) {
    last_stats_ = now;
    const std::uint64_t underruns = underruns_base_ + camera_->stream_statistics().underruns;
    std::lock_guard lock(mutex_);
    counters_.stream_underruns = underruns;
  }
  // Register reads (PTP, temperature) at most one per pass, and only on a pass that has just
  // taken a frame (or, for PTP, while a triggered camera waits; its loss is the heartbeat's
  // to see): a GVCP read from a camera that vanished blocks for all its retries (about
  // 2.5 s) and delays the loss detection below by as much. Both reads on the session's first
  // frame, as before, delayed it by 5 s when the camera died right then (stop 28's CI), so
  // the first reads come a little into the session (start_stream).
  const bool just_took_a_frame = outcome == BufferOutcome::Good;
  if (seconds_between(last_ptp_, now) >= 1.0 && (just_took_a_frame || config_.trigger.mode != TriggerMode::Free)) {
    last_ptp_ = now;
    std::optional<PtpReading> ptp = camera_->read_ptp();
    if (ptp) {
      ptp->tai = config_.ptp.tai;
      ptp->to_realtime_ns = ptp_to_realtime_offset_ns(config_.ptp.tai);
    }
    std::lock_guard lock(mutex_);
    session_status_.ptp = std::move(ptp);
  } else if (just_took_a_frame && seconds_between(last_temperature_, now) >= 5.0) {
    last_temperature_ = now;
    const std::optional<double> t = camera_->read_temperature_c();
    std::lock_guard lock(mutex_);
    session_status_.temperature_c = t;
  }

  if (camera_->control_lost()) {
    lose("control of the camera was lost (GigE Vision heartbeat)");
    return;
  }
  // A triggered camera sends nothing until its trigger: silence is waiting, not loss (the
  // heartbeat above still catches a camera that is gone).
  if (config_.trigger.mode != TriggerMode::Free)
    return;
  const double silent = seconds_between(last_good_, now);
  if (silent > lost_after_seconds()) {
    CameraCounters c;
    {
      std::lock_guard lock(mutex_);
      c = counters_;
    }
    lose("no good frame for " + seconds_text(silent) + " (so far " + std::to_string(c.frames_incomplete) +
         " incomplete, " + std::to_string(c.frames_timeout) + " timed out)");
  }
}

void CameraRunner::first_frame_of_session(Clock::time_point now) {
  session_streamed_ = true;
  backoff_.reset();
  last_logged_delay_ = -1.0;
  last_attempt_summary_.clear();
  if (had_loss_) {
    had_loss_ = false;
    const double outage = seconds_between(outage_start_, now);
    std::uint64_t reconnects = 0;
    {
      std::lock_guard lock(mutex_);
      reconnects = ++counters_.reconnects;
      session_status_.last_outage_s = outage;
    }
    log_(LogLevel::Info, "camera '" + serial_ + "' streaming again after " + seconds_text(outage) + " (reconnect " +
                             std::to_string(reconnects) + "): " + opened_description_);
  } else if (outage_) {
    log_(LogLevel::Info, "camera '" + serial_ + "' streaming: " + opened_description_);
  } else {
    log_(LogLevel::Info, "camera '" + serial_ + "' streaming");
  }
  outage_ = false;
}

void CameraRunner::lose(const std::string &reason) {
  if (session_streamed_ && !had_loss_) {
    // The outage runs from the last good frame, so it covers detection too.
    outage_start_ = last_good_;
    had_loss_ = true;
  }
  {
    std::lock_guard lock(mutex_);
    if (session_streamed_)
      ++counters_.losses;
    session_status_.last_error = reason;
    session_status_.ptp.reset(); // read again from the next session's camera
  }
  if (session_streamed_)
    log_(LogLevel::Warning, "camera '" + serial_ + "' lost: " + reason);
  else // a reopened camera that never delivered: one line, not one per attempt
    report_attempt("opened, but no good frame", "opened, but " + reason);
  outage_ = true;
  underruns_base_ += camera_->stream_statistics().underruns;
  camera_->mark_lost();
  hand_to_teardown(std::move(camera_));
  move_to(CameraState::Lost, reason);
}

void CameraRunner::reload() {
  // The camera is alive (it streams), so it is released here, at once: reopening it
  // while a teardown still holds its control channel would fail.
  log_(LogLevel::Info, "camera '" + serial_ + "': reopening with the reloaded config");
  camera_->stop_streaming();
  camera_.reset();
  retry_now_ = true;
  move_to(CameraState::Lost, "config reloaded");
}

void CameraRunner::report_attempt(const std::string &summary, const std::string &message) {
  outage_ = true;
  if (summary != last_attempt_summary_)
    log_(LogLevel::Warning, "camera '" + serial_ + "': " + message);
  last_attempt_summary_ = summary;
}

void CameraRunner::hand_to_teardown(std::unique_ptr<AravisCamera> camera) {
  {
    std::lock_guard lock(teardown_->mutex);
    teardown_->pending.push_back(std::move(camera));
  }
  teardown_->changed.notify_all();
}

void CameraRunner::wait_before_retry() {
  if (retry_now_) {
    retry_now_ = false;
    move_to(CameraState::Reopening, "config reloaded");
    return;
  }
  const double delay = backoff_.next().count();
  if (delay != last_logged_delay_) {
    log_(
        LogLevel::Info,
        "camera '" + serial_ + "': next attempt in " + seconds_text(delay) +
            (delay >= backoff_.max().count() ? " (and every " + seconds_text(backoff_.max().count()) + " after)" : ""));
    last_logged_delay_ = delay;
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(delay));
  for (;;) {
    requests_.serve(camera_.get()); // none while Lost: answered "not connected"
    std::unique_lock lock(mutex_);
    if (stop_requested_)
      return;
    if (pending_config_)
      break; // a new config is worth trying at once
    if (!wake_.wait_until(lock, deadline, [&] { return stop_requested_ || requests_.pending() || pending_config_; }))
      break;
    if (stop_requested_)
      return;
  }
  move_to(CameraState::Reopening, "retry after " + seconds_text(delay));
}

} // namespace polar::camera

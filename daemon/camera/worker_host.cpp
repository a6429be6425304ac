#include "camera/worker_host.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "camera/camera_worker.h"
#include "camera/feature_settings.h"
#include "core/clock.h"

namespace polar::camera {
namespace {

using Clock = std::chrono::steady_clock;

std::string exit_text(int status) {
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status))
    return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended (wait status " + std::to_string(status) + ")";
}

void add(CameraCounters &to, const CameraCounters &c) {
  to.frames_good += c.frames_good;
  to.frames_incomplete += c.frames_incomplete;
  to.frames_timeout += c.frames_timeout;
  to.frames_mismatch += c.frames_mismatch;
  to.frames_other += c.frames_other;
  to.frames_dropped += c.frames_dropped;
  to.frames_missing += c.frames_missing;
  to.stream_underruns += c.stream_underruns;
  to.losses += c.losses;
  to.reconnects += c.reconnects;
  to.open_failures += c.open_failures;
  to.pending_teardowns += c.pending_teardowns;
  to.worker_crashes += c.worker_crashes;
  to.worker_restarts += c.worker_restarts;
  to.frames_rejected += c.frames_rejected;
}

constexpr int kRingSlots = 4;
constexpr int kMaxLogLinesPerSecond = 50;

} // namespace

WorkerHost::WorkerHost(CameraConfig config, SupervisorOptions options)
    : serial_(config.serial), options_(std::move(options)), log_(log_or_default(options_.log)),
      session_(options_.on_state_change, log_), queue_(options_.queue_capacity, options_.drop_policy),
      backoff_(options_.initial_backoff, std::chrono::duration<double>(config.reconnect_max_backoff_s)),
      config_(std::move(config)) {}

WorkerHost::~WorkerHost() { stop(); }

void WorkerHost::start() {
  std::lock_guard lock(mutex_);
  if (thread_.joinable() || stop_requested_)
    return;
  thread_ = std::thread([this] { run(); });
}

void WorkerHost::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable())
    thread_.join();
  queue_.close();
  fail_pending("camera '" + serial_ + "': stopped, taking no requests");
}

bool WorkerHost::stop_requested() {
  std::lock_guard lock(mutex_);
  return stop_requested_;
}

pid_t WorkerHost::worker_pid() const {
  std::lock_guard lock(mutex_);
  return pid_;
}

CameraStatus WorkerHost::status() const {
  std::lock_guard lock(mutex_);
  CameraStatus s = worker_status_;
  s.state = session_.state();
  s.state_seconds = seconds_between(session_.since(), Clock::now());
  CameraCounters c = base_;
  add(c, worker_status_.counters);
  // Frames are counted where they are published; the worker's own count is of frames sent.
  c.frames_good = own_.frames_good;
  c.losses += own_.losses;
  c.reconnects += own_.reconnects;
  c.worker_crashes = own_.worker_crashes;
  c.worker_restarts = own_.worker_restarts;
  c.frames_rejected = own_.frames_rejected;
  c.frames_missing += own_.frames_missing;
  c.frames_dropped_before_queue = c.frames_dropped; // the workers' drops, before queue_ and its tap
  c.frames_dropped += queue_.dropped();
  s.counters = c;
  s.session = sessions_base_ + worker_status_.session;
  s.last_error = last_error_;
  s.last_outage_s = last_outage_s_;
  return s;
}

std::string WorkerHost::not_connected_message() const {
  return "camera '" + serial_ + "' is not connected (state " + std::string(camera_state_name(session_.state())) + ")";
}

// ------------------------------------------------------------------ requests (any thread)

Status WorkerHost::send(const std::string &bytes) {
  std::lock_guard lock(mutex_);
  if (!socket_)
    return Status::error("no camera worker");
  return send_datagram(socket_.get(), bytes, -1, false);
}

void WorkerHost::get_features(std::vector<std::string> names,
                              std::function<void(FeatureResult<NamedFeatureValues>)> done) {
  for (const auto &name : names) {
    const FeatureSpec *spec = find_allowed_feature(name);
    if (!spec)
      return done(FeatureError{FeatureErrorCode::UnknownFeature, name,
                               "unknown feature '" + name + "'; accepted: " + allowed_feature_names()});
    if (spec->type == FeatureType::Command)
      return done(command_read_error(*spec));
  }
  std::optional<FeatureError> refused;
  WorkerFeatureRequest request;
  {
    std::lock_guard lock(mutex_);
    if (stop_requested_)
      refused = FeatureError{FeatureErrorCode::Unavailable, "", "camera '" + serial_ + "': stopped, taking no requests"};
    else if (!socket_)
      refused = FeatureError{FeatureErrorCode::Unavailable, "", not_connected_message()};
    else if (int(pending_.size()) >= options_.max_pending_requests)
      refused = FeatureError{FeatureErrorCode::Busy, "",
                             "camera '" + serial_ + "': too many pending requests (" +
                                 std::to_string(options_.max_pending_requests) + "); try again"};
    else {
      request.id = next_request_++;
      request.get_names = names;
      if (!send_datagram(socket_.get(), encode_request(request), -1, false).ok())
        refused = FeatureError{FeatureErrorCode::Busy, "", "camera '" + serial_ + "': the camera worker is not reading"};
      else
        pending_[request.id] = Pending{std::move(names), false, std::move(done)};
    }
  }
  if (refused)
    done(*refused);
}

void WorkerHost::set_feature(std::string name, FeatureValue value, FeatureDone done) {
  const FeatureSpec *spec = find_allowed_feature(name);
  if (!spec)
    return done(FeatureError{FeatureErrorCode::UnknownFeature, name,
                             "unknown feature '" + name + "'; accepted: " + allowed_feature_names()});
  if (!spec->writable)
    return done(
        FeatureError{FeatureErrorCode::ReadOnly, name, name + " is read-only; writable: " + writable_feature_names()});
  std::optional<FeatureError> refused;
  {
    std::lock_guard lock(mutex_);
    if (stop_requested_)
      refused = FeatureError{FeatureErrorCode::Unavailable, name, "camera '" + serial_ + "': stopped, taking no requests"};
    else if (!socket_)
      refused = FeatureError{FeatureErrorCode::Unavailable, name, not_connected_message()};
    else if (int(pending_.size()) >= options_.max_pending_requests)
      refused = FeatureError{FeatureErrorCode::Busy, name,
                             "camera '" + serial_ + "': too many pending requests (" +
                                 std::to_string(options_.max_pending_requests) + "); try again"};
    else {
      WorkerFeatureRequest request;
      request.id = next_request_++;
      request.set_name = name;
      request.set_value = std::move(value);
      if (!send_datagram(socket_.get(), encode_request(request), -1, false).ok())
        refused =
            FeatureError{FeatureErrorCode::Busy, name, "camera '" + serial_ + "': the camera worker is not reading"};
      else
        pending_[request.id] = Pending{{name}, true, [done = std::move(done)](FeatureResult<NamedFeatureValues> r) {
                                         if (is_error(r))
                                           done(error_of(r));
                                         else
                                           done(value_of(r).front().second);
                                       }};
    }
  }
  if (refused)
    done(*refused);
}

void WorkerHost::reconfigure(CameraConfig config) {
  config.serial = serial_; // CameraSupervisor::reconfigure logged a different one
  std::lock_guard lock(mutex_);
  config_ = config;
  if (socket_)
    (void)send_datagram(socket_.get(), encode_reconfigure(config), -1, false); // else the next worker starts with it
}

void WorkerHost::fail_pending(const std::string &message) {
  std::map<std::uint64_t, Pending> pending;
  {
    std::lock_guard lock(mutex_);
    pending.swap(pending_);
  }
  for (auto &[id, p] : pending)
    p.done(FeatureError{FeatureErrorCode::Unavailable, p.set ? p.names.front() : "", message});
}

// ------------------------------------------------------------------ the host thread

void WorkerHost::move_to(CameraState to, const std::string &reason) {
  if (session_.state() != to)
    (void)session_.transition(to, reason);
}

void WorkerHost::run() {
  pthread_setname_np(pthread_self(), "polar-cam-host");
  bool first = true;
  while (!stop_requested()) {
    if (!first) {
      std::lock_guard lock(mutex_);
      ++own_.worker_restarts;
    }
    first = false;
    if (spawn())
      serve_worker();
    if (stop_requested())
      break;
    move_to(CameraState::Lost, "camera worker gone");
    const double delay = backoff_.next().count();
    std::unique_lock lock(mutex_);
    if (wake_.wait_for(lock, std::chrono::duration<double>(delay), [&] { return stop_requested_; }))
      break;
    lock.unlock();
    move_to(CameraState::Reopening, "restarting the camera worker after " + seconds_text(delay));
  }
  move_to(CameraState::Idle, "stopped");
}

bool WorkerHost::spawn() {
  if (options_.worker_command.empty()) {
    log_(LogLevel::Error, "camera '" + serial_ + "': no camera worker command (SupervisorOptions::worker_command)");
    return false;
  }
  Result<std::pair<UniqueFd, UniqueFd>> pair = make_worker_socketpair();
  if (!pair) {
    log_(LogLevel::Error, pair.message());
    return false;
  }
  const std::string &path = options_.worker_command.front();
  std::vector<char *> argv;
  for (const auto &a : options_.worker_command)
    argv.push_back(const_cast<char *>(a.c_str()));
  if (!options_.worker_process_name.empty())
    argv.front() = const_cast<char *>(options_.worker_process_name.c_str());
  argv.push_back(nullptr);
  const int child_end = pair->second.get();
  const pid_t pid = ::fork();
  if (pid < 0) {
    log_(LogLevel::Error, std::string("camera '") + serial_ + "': cannot start the camera worker: fork: " +
                              std::strerror(errno));
    return false;
  }
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    if (child_end == kWorkerSocketFd)
      ::fcntl(child_end, F_SETFD, 0);
    else if (::dup2(child_end, kWorkerSocketFd) < 0)
      ::_exit(127);
    ::close_range(kWorkerSocketFd + 1, ~0U, 0);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    ::execv(path.c_str(), argv.data());
    ::_exit(127);
  }
  pair->second.reset();
  Status started;
  {
    // Start goes first, before any other thread can send a request on the new socket.
    std::lock_guard lock(mutex_);
    started = send_datagram(pair->first.get(), encode_start(config_, options_, kRingSlots), -1, false);
    socket_ = std::move(pair->first);
    pid_ = pid;
  }
  if (!started) // the worker then exits (no start message); serve_worker() reaps it
    log_(LogLevel::Error, "camera '" + serial_ + "': cannot start the camera worker: " + started.message());
  acceptor_.reset();
  ring_.reset();
  streamed_since_start_ = false;
  last_worker_session_ = 0;
  last_heard_ = Clock::now();
  log_(LogLevel::Info, "camera '" + serial_ + "': camera worker started (pid " + std::to_string(pid) + ")");
  return true; // a worker that cannot start says so by exiting; serve_worker() reaps it
}

void WorkerHost::serve_worker() {
  Datagram d;
  std::string why;
  int log_lines = 0;
  std::uint64_t logs_suppressed = 0;
  auto log_window = Clock::now();
  for (;;) {
    if (stop_requested())
      return end_worker("stopped", true);
    const ReceiveOutcome outcome =
        receive_datagram(socket_.get(), d, std::chrono::milliseconds(100), kMaxWorkerMessageBytes, why);
    const auto now = Clock::now();
    if (outcome == ReceiveOutcome::Closed)
      return end_worker("its socket closed", false);
    if (outcome == ReceiveOutcome::Refused)
      return end_worker("it sent " + why, false);
    if (outcome == ReceiveOutcome::Message) {
      last_heard_ = now;
      Result<WorkerMessage> m = decode_worker_message(d.bytes);
      if (!m)
        return end_worker(m.message(), false);
      if (auto *line = std::get_if<WorkerLog>(&*m)) {
        // A worker cannot flood polard's log.
        if (seconds_between(log_window, now) >= 1.0) {
          if (logs_suppressed)
            log_(LogLevel::Warning, "camera worker: " + std::to_string(logs_suppressed) + " log lines suppressed");
          log_window = now;
          log_lines = 0;
          logs_suppressed = 0;
        }
        if (++log_lines <= kMaxLogLinesPerSecond)
          log_(line->level, "camera worker: " + line->text);
        else
          ++logs_suppressed;
        continue;
      }
      if (auto *frame = std::get_if<WorkerFrame>(&*m)) {
        const FrameVerdict verdict = ring_ ? acceptor_.accept(*frame)
                                           : FrameVerdict{FrameVerdict::ProtocolError,
                                                          "camera worker broke the protocol: frame without a ring"};
        if (verdict.kind == FrameVerdict::ProtocolError)
          return end_worker(verdict.message, false);
        handle_frame(*frame, verdict);
        continue;
      }
      if (auto *ring = std::get_if<WorkerRing>(&*m)) {
        if (!d.fd)
          return end_worker("camera worker broke the protocol: a ring without its memfd", false);
        Result<FrameRingReader> mapped = FrameRingReader::map(std::move(d.fd), ring->slots, ring->slot_bytes);
        if (!mapped)
          return end_worker(mapped.message(), false);
        ring_.emplace(std::move(*mapped));
        acceptor_.set_ring(*ring);
        continue;
      }
      if (auto *state = std::get_if<WorkerStateChange>(&*m)) {
        // The worker's first Idle -> X is the parent's Reopening/Idle -> X; its Idle at the
        // end is the parent's to decide.
        if (state->to != CameraState::Idle && state->to != session_.state() &&
            is_allowed_transition(session_.state(), state->to))
          move_to(state->to, state->reason);
        continue;
      }
      if (auto *status = std::get_if<WorkerStatus>(&*m)) {
        std::lock_guard lock(mutex_);
        const std::string previous_error = worker_status_.last_error;
        const double previous_outage = worker_status_.last_outage_s;
        worker_status_ = status->status;
        last_worker_session_ = std::max(last_worker_session_, worker_status_.session);
        if (!worker_status_.last_error.empty() && worker_status_.last_error != previous_error)
          last_error_ = worker_status_.last_error;
        if (worker_status_.last_outage_s != previous_outage && worker_status_.last_outage_s > 0)
          last_outage_s_ = worker_status_.last_outage_s;
        continue;
      }
      if (auto *reply = std::get_if<WorkerReply>(&*m)) {
        handle_reply(*reply);
        continue;
      }
    }
    if (seconds_between(last_heard_, now) > std::chrono::duration<double>(options_.worker_silence_limit).count())
      return end_worker("it sent nothing for " + seconds_text(seconds_between(last_heard_, now)), false);
  }
}

void WorkerHost::handle_frame(const WorkerFrame &f, const FrameVerdict &verdict) {
  const auto now = Clock::now();
  if (verdict.kind == FrameVerdict::Refused) {
    (void)send(encode_release(f.ring, f.slot));
    std::uint64_t rejected;
    {
      std::lock_guard lock(mutex_);
      rejected = ++own_.frames_rejected;
    }
    ++rejects_unlogged_;
    if (seconds_between(last_reject_log_, now) >= 1.0) {
      log_(LogLevel::Warning, "camera '" + serial_ + "': " + verdict.message + " (" + std::to_string(rejected) +
                                  " refused so far)");
      last_reject_log_ = now;
      rejects_unlogged_ = 0;
    }
    return;
  }
  // Copied out before anything uses the bytes: the worker may write the slot at any time.
  const auto bytes = ring_->slot(f.slot, f.bytes);
  spare_.data.assign(bytes.begin(), bytes.end());
  (void)send(encode_release(f.ring, f.slot));
  last_worker_session_ = std::max(last_worker_session_, f.session);
  spare_.frame_id = f.frame_id;
  spare_.sequence = ++sequence_;
  spare_.timestamp_ns = f.timestamp_ns;
  spare_.host_timestamp_ns = f.host_timestamp_ns;
  spare_.geometry = f.geometry;
  spare_.exposure_us = f.exposure_us;
  spare_.gain_db = f.gain_db;
  {
    std::lock_guard lock(mutex_);
    spare_.session = sessions_base_ + f.session;
    ++own_.frames_good;
    // A worker counts the frames its camera skipped; those skipped while no worker ran show
    // as the gap between the last worker's last frame and this one's first.
    // A new worker's first frame may come before its first status: the rate of the last one.
    if (worker_status_.frame_rate > 0)
      frame_rate_seen_ = worker_status_.frame_rate;
    const std::uint64_t missing = worker_gaps_.next(f.frame_id, own_.worker_restarts,
                                                    seconds_between(last_frame_, now), frame_rate_seen_);
    if (!streamed_since_start_)
      own_.frames_missing += missing;
  }
  last_frame_ = now;
  if (!streamed_since_start_) {
    streamed_since_start_ = true;
    backoff_.reset();
    if (had_crash_loss_) {
      had_crash_loss_ = false;
      const double outage = seconds_between(outage_start_, now);
      {
        std::lock_guard lock(mutex_);
        ++own_.reconnects;
        last_outage_s_ = outage;
      }
      log_(LogLevel::Info, "camera '" + serial_ + "' streaming again after " + seconds_text(outage) +
                               " (camera worker restarted)");
    }
  }
  queue_.push(spare_); // drops are counted by the queue
}

void WorkerHost::handle_reply(WorkerReply &reply) {
  Pending p;
  {
    std::lock_guard lock(mutex_);
    auto it = pending_.find(reply.id);
    if (it == pending_.end()) {
      log_(LogLevel::Warning, "camera '" + serial_ + "': camera worker answered request " + std::to_string(reply.id) +
                                  ", which is not pending; ignored");
      return;
    }
    p = std::move(it->second);
    pending_.erase(it);
  }
  if (!is_error(reply.result)) {
    if (const std::string why = reply_mismatch(p.names, value_of(reply.result)); !why.empty()) {
      log_(LogLevel::Warning, "camera '" + serial_ + "': camera worker's answer refused: " + why);
      return p.done(FeatureError{FeatureErrorCode::CameraError, p.set ? p.names.front() : "",
                                 "camera '" + serial_ + "': invalid answer from the camera worker: " + why});
    }
    if (p.set) {
      // The next worker opens the camera as the client left it (camera/feature_settings.h).
      std::lock_guard lock(mutex_);
      record_feature_set(config_, p.names.front(), value_of(reply.result).front().second);
    }
  }
  p.done(std::move(reply.result));
}

void WorkerHost::end_worker(const std::string &why, bool stopping) {
  pid_t pid;
  {
    std::lock_guard lock(mutex_);
    pid = pid_;
  }
  int status = 0;
  bool reaped = false;
  if (stopping)
    (void)send(encode_stop());
  // A worker told to stop releases its camera (teardown_grace at most); one that closed its
  // socket is exiting; one that broke the protocol or went silent is killed at once.
  const auto patience = stopping ? options_.teardown_grace + std::chrono::seconds(2)
                        : why == "its socket closed" ? std::chrono::milliseconds(2000)
                                                     : std::chrono::milliseconds(0);
  const auto deadline = Clock::now() + patience;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid || (r < 0 && errno != EINTR)) {
      reaped = r == pid;
      break;
    }
    if (Clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      reaped = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::string how = reaped ? exit_text(status) : "is gone";
  const bool was_streaming = session_.state() == CameraState::Streaming;
  {
    std::lock_guard lock(mutex_);
    socket_.reset();
    pid_ = 0;
    add(base_, worker_status_.counters);
    base_.frames_good = 0; // counted by own_
    sessions_base_ += last_worker_session_;
    worker_status_.counters = {};
    worker_status_.session = 0;
    if (!stopping) {
      ++own_.worker_crashes;
      last_error_ = "camera worker (pid " + std::to_string(pid) + ") " + how + ": " + why;
      if (was_streaming) {
        ++own_.losses;
        if (!had_crash_loss_) {
          had_crash_loss_ = true;
          outage_start_ = last_frame_;
        }
      }
    }
  }
  ring_.reset();
  acceptor_.reset();
  last_worker_session_ = 0;
  if (stopping) {
    log_(LogLevel::Debug, "camera '" + serial_ + "': camera worker (pid " + std::to_string(pid) + ") " + how);
    fail_pending("camera '" + serial_ + "': stopped, taking no requests");
    return;
  }
  log_(LogLevel::Warning, "camera '" + serial_ + "': camera worker (pid " + std::to_string(pid) + ") " + how + " (" +
                              why + "); restarting it");
  fail_pending("camera '" + serial_ + "': the camera worker " + how + " (state Lost); try again");
}

} // namespace polar::camera

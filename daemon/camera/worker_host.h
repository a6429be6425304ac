#pragma once
// polard's side of Process isolation (docs/camera-worker.md): starts the camera worker
// (SupervisorOptions::worker_command, its socket as fd 3), feeds the frames it announces
// into a FrameQueue after validating every message (worker_messages.h: decode, then
// FrameAcceptor), forwards feature requests and reloads, mirrors its state and status,
// and when it dies — abort, signal, exit, silence, a broken protocol — counts the crash,
// logs it once, answers its pending requests Unavailable and starts a new one after the
// reconnect backoff. The queue, the frame sequence and the counters outlive every worker.
//
// Threads: one ("polar-cam-host") spawns and reaps workers and reads their messages;
// the public methods may be called from any thread.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <sys/types.h>
#include <thread>
#include <vector>

#include "camera/camera_options.h"
#include "camera/frame_ids.h"
#include "camera/frame_queue.h"
#include "camera/frame_ring.h"
#include "camera/reconnect_backoff.h"
#include "camera/worker_channel.h"
#include "camera/worker_messages.h"

namespace polar::camera {

class WorkerHost {
public:
  WorkerHost(CameraConfig config, SupervisorOptions options);
  ~WorkerHost(); // stop()
  WorkerHost(const WorkerHost &) = delete;
  WorkerHost &operator=(const WorkerHost &) = delete;

  void start();
  void stop();
  FrameQueue &queue() { return queue_; }
  CameraState state() const { return session_.state(); }
  CameraStatus status() const;
  void get_features(std::vector<std::string> names, std::function<void(FeatureResult<NamedFeatureValues>)> done);
  void set_feature(std::string name, FeatureValue value, FeatureDone done);
  void reconfigure(CameraConfig config);
  // The running worker's pid, 0 when none (tests).
  pid_t worker_pid() const;

private:
  struct Pending {
    std::vector<std::string> names; // a get asks these; a set has one
    bool set = false;
    std::function<void(FeatureResult<NamedFeatureValues>)> done;
  };

  void run();
  bool spawn();
  // Reads and handles the worker's messages until it is gone or stop is asked.
  void serve_worker();
  void handle_frame(const WorkerFrame &frame, const FrameVerdict &verdict);
  void handle_reply(WorkerReply &reply);
  // Kills (if needed) and reaps the worker; the crash is counted unless `stopping`.
  void end_worker(const std::string &why, bool stopping);
  void move_to(CameraState to, const std::string &reason);
  Status send(const std::string &bytes); // any thread; never blocks (mutex_ not held)
  void fail_pending(const std::string &message);
  std::string not_connected_message() const;
  bool stop_requested();

  const std::string serial_;
  const SupervisorOptions options_;
  const LogFn log_;
  CameraSession session_;
  FrameQueue queue_;
  ReconnectBackoff backoff_;

  // Host thread only.
  FrameAcceptor acceptor_;
  std::optional<FrameRingReader> ring_;
  RawFrame spare_;
  std::uint64_t sequence_ = 0;
  std::uint64_t last_worker_session_ = 0;
  bool streamed_since_start_ = false; // the current worker delivered a frame
  bool had_crash_loss_ = false;       // a worker died while streaming; reconnect not yet counted
  std::chrono::steady_clock::time_point last_frame_, last_heard_, outage_start_, last_reject_log_;
  std::uint64_t rejects_unlogged_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
  CameraConfig config_;          // the one the next worker starts with
  UniqueFd socket_;              // to the running worker (sends from any thread, under mutex_)
  pid_t pid_ = 0;
  std::uint64_t next_request_ = 1;
  std::map<std::uint64_t, Pending> pending_;
  CameraStatus worker_status_;   // the running worker's last status
  CameraCounters base_;          // counts of workers that are gone
  std::uint64_t sessions_base_ = 0;
  FrameIdGaps worker_gaps_;       // frames skipped between one worker's last frame and the next's first
  double frame_rate_seen_ = 0.0;  // the camera's frame rate as a worker last reported it
  CameraCounters own_;           // worker_crashes, worker_restarts, frames_rejected, frames_good, frames_missing, losses, reconnects
  std::string last_error_;
  double last_outage_s_ = 0.0;
  std::thread thread_;
};

} // namespace polar::camera

#pragma once
// Keeps one camera streaming for the life of the daemon: opens it, streams into a
// bounded FrameQueue, detects loss, reconnects with backoff — without a process restart.
// Where Aravis runs is SupervisorOptions::isolation:
//  - Thread (default): in this process, on the supervisor's threads (CameraRunner,
//    camera_runner.h, describes the loop, its threads, loss and logging).
//  - Process: in a child process, `polard --camera-worker` (camera_worker.h), supervised
//    by WorkerHost (worker_host.h): a hostile stream packet that makes Aravis abort kills
//    only the child, which is restarted; frames come through shared memory and every
//    message of the child is validated (docs/camera-worker.md).
// The API is the same either way; the consumer cannot tell them apart except by the
// Process-only counters (worker_crashes, worker_restarts, frames_rejected).
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera_features.h"
#include "camera/camera_options.h"
#include "camera/feature_requests.h"
#include "camera/frame_queue.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"

namespace polar::camera {

class CameraRunner;
class WorkerHost;

class CameraSupervisor {
public:
  CameraSupervisor(CameraConfig config, SupervisorOptions options = {});
  ~CameraSupervisor(); // stop()
  CameraSupervisor(const CameraSupervisor &) = delete;
  CameraSupervisor &operator=(const CameraSupervisor &) = delete;

  void start();
  // Stops the supervisor (the queue is closed, pending requests are answered Unavailable) and
  // releases the camera. Returns within about a second plus teardown_grace (Process: plus
  // up to 2 s for the worker to exit, then it is killed).
  void stop();

  // The consumer API: the next good frame, oldest first, waiting up to `timeout`.
  // `frame`'s previous storage is recycled (see FrameQueue). False on timeout or stop.
  bool next_frame(RawFrame &frame, std::chrono::milliseconds timeout) { return queue().pop(frame, timeout); }
  FrameQueue &queue();
  // Every good frame this supervisor delivers, before its queue (camera/frame_tap.h).
  FrameTap &frame_tap() { return queue().tap(); }

  CameraState state() const;
  CameraStatus status() const;

  // Feature requests, executed by the camera loop (see camera/feature_requests.h);
  // `done` is called exactly once, on the loop's thread (Process: polard's thread that
  // reads the worker) or (for requests refused at once) on the caller's. Names must be
  // allow-listed (allowed_features()); get is all-or-nothing. Process: pending requests
  // of a worker that dies are answered Unavailable.
  void get_features(std::vector<std::string> names, std::function<void(FeatureResult<NamedFeatureValues>)> done);
  // Geometry features stop acquisition, change the value and restart it.
  void set_feature(std::string name, FeatureValue value, FeatureDone done);
  // Blocking forms for callers that may wait (tests, tools); Busy after `timeout`.
  FeatureResult<FeatureValue> get_feature(const std::string &name, std::chrono::milliseconds timeout);
  FeatureResult<FeatureValue> set_feature(const std::string &name, FeatureValue value,
                                          std::chrono::milliseconds timeout);
  // Replaces the config (reload): the camera is closed and reopened with it (not counted
  // as a loss). Config keys that are set are applied; features it leaves unset keep the
  // camera's current values. The serial cannot change (a different one is logged as an
  // error and ignored).
  void reconfigure(CameraConfig config);

  // Process isolation: the running worker's pid (0 while none runs); 0 in Thread isolation.
  pid_t worker_pid() const;

private:
  const std::string serial_;
  const LogFn log_;
  std::unique_ptr<CameraRunner> runner_; // Thread
  std::unique_ptr<WorkerHost> host_;     // Process
};

} // namespace polar::camera

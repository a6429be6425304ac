#pragma once
// The in-process camera loop: keeps one camera streaming from this process (Thread
// isolation of CameraSupervisor, and what `polard --camera-worker` runs in Process
// isolation). Opens it, streams into a bounded FrameQueue, detects loss, tears the dead
// session down, rediscovers, reopens, re-applies the config and resumes — forever, with
// exponential backoff.
//
// Threads
//  - The supervisor thread ("polar-camera") owns every Aravis object of the live
//    session and is the only one that calls into Aravis for it: it takes buffers from
//    the stream's output queue (never doing work on Aravis' stream thread), copies good
//    frames into the FrameQueue, checks for loss, and executes feature requests, which
//    other threads queue through get_features()/set_feature().
//  - The teardown thread ("polar-cam-down") destroys sessions handed to it: a camera
//    that vanished takes seconds to release (GVCP retries), which must block neither
//    the supervisor (it is already looking for the camera again) nor the daemon's
//    control or watchdog threads.
//  - Consumers call next_frame() (or queue().pop()) from any thread; status() and
//    state() are non-blocking and may be called from any thread.
//
// Loss is detected by Aravis' control-lost signal (GigE heartbeat; fires ~6 s after a
// camera vanishes) or by no good frame for lost_after_s (never less than 3 frame
// periods), whichever comes first. Logging: one line per state change that matters,
// one per backoff step, a failed attempt only when its reason differs from the last;
// nothing per frame and no repeated lines while a camera stays away.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "camera/aravis_camera.h"
#include "camera/camera_features.h"
#include "camera/camera_log.h"
#include "camera/camera_options.h"
#include "camera/camera_state.h"
#include "camera/feature_requests.h"
#include "camera/frame_ids.h"
#include "camera/frame_queue.h"
#include "camera/raw_frame.h"
#include "camera/reconnect_backoff.h"
#include "config/daemon_config.h"

namespace polar::camera {

class CameraRunner {
public:
  CameraRunner(CameraConfig config, SupervisorOptions options = {});
  ~CameraRunner(); // stop()
  CameraRunner(const CameraRunner &) = delete;
  CameraRunner &operator=(const CameraRunner &) = delete;

  void start();
  // Stops the supervisor (the queue is closed, pending requests are answered Unavailable) and
  // releases the camera. Returns within about a second plus teardown_grace.
  void stop();

  // The consumer API: the next good frame, oldest first, waiting up to `timeout`.
  // `frame`'s previous storage is recycled (see FrameQueue). False on timeout or stop.
  bool next_frame(RawFrame &frame, std::chrono::milliseconds timeout) { return queue_.pop(frame, timeout); }
  FrameQueue &queue() { return queue_; }

  CameraState state() const { return session_.state(); }
  CameraStatus status() const;

  // Feature requests, executed on the supervisor thread (see camera/feature_requests.h);
  // `done` is called exactly once, on that thread or (for requests refused at once) on the
  // caller's. Names must be allow-listed (allowed_features()); get is all-or-nothing.
  void get_features(std::vector<std::string> names, std::function<void(FeatureResult<NamedFeatureValues>)> done) {
    requests_.get_features(std::move(names), std::move(done));
  }
  // Geometry features stop acquisition, change the value and restart it.
  void set_feature(std::string name, FeatureValue value, FeatureDone done) {
    requests_.set_feature(std::move(name), std::move(value), std::move(done));
  }
  // Blocking forms for callers that may wait (tests, tools); Busy after `timeout`.
  FeatureResult<FeatureValue> get_feature(const std::string &name, std::chrono::milliseconds timeout) {
    return requests_.get_feature(name, timeout);
  }
  FeatureResult<FeatureValue> set_feature(const std::string &name, FeatureValue value,
                                          std::chrono::milliseconds timeout) {
    return requests_.set_feature(name, std::move(value), timeout);
  }
  // Replaces the config (reload): the camera is closed and reopened with it (not counted
  // as a loss). Config keys that are set are applied; features it leaves unset keep the
  // camera's current values. The serial cannot change (a different one is logged as an
  // error and ignored).
  void reconfigure(CameraConfig config);

private:
  struct Teardown;

  void run();
  void try_open(const char *why);
  void start_stream();
  void pump();
  void wait_before_retry();
  void first_frame_of_session(std::chrono::steady_clock::time_point now);
  void lose(const std::string &reason);
  void reload();
  void hand_to_teardown(std::unique_ptr<AravisCamera> camera);
  void move_to(CameraState to, std::string_view reason);
  // Writes a feature of the open camera (FeatureRequestHooks::set).
  void do_set_feature(const FeatureSpec &spec, const FeatureValue &value, const FeatureDone &done);
  void publish_session_status();
  void note_failure(const std::string &message, bool loss);
  // Logs a failed attempt unless it failed like the previous one.
  void report_attempt(const std::string &summary, const std::string &message);
  double lost_after_seconds() const;
  std::string not_connected_message() const;

  const std::string serial_; // config_.serial, readable from any thread
  CameraConfig config_;      // supervisor thread (replaced via pending_config_)
  const SupervisorOptions options_;
  const LogFn log_;
  CameraSession session_;
  FrameQueue queue_;
  ReconnectBackoff backoff_;
  FeatureRequests requests_;

  // Supervisor thread only.
  std::unique_ptr<AravisCamera> camera_;
  RawFrame spare_; // storage the next frame is copied into
  std::uint64_t sequence_ = 0;
  std::uint64_t session_id_ = 0;
  std::chrono::steady_clock::time_point last_good_, last_stats_, last_temperature_, last_ptp_, last_buffer_;
  FrameIdGaps frame_id_gaps_; // frames the camera sent that never arrived
  std::chrono::steady_clock::time_point outage_start_;
  bool session_streamed_ = false; // the current session delivered a good frame
  bool had_loss_ = false;         // a streaming session was lost; reconnect not yet counted
  bool outage_ = false;           // no good frame since the last loss or failed attempt
  bool retry_now_ = false;        // reopen without backoff (config reloaded)
  std::string last_attempt_summary_;
  std::string opened_description_;
  double last_logged_delay_ = -1.0;
  StreamStatistics stream_base_; // statistics of sessions already torn down
  std::uint64_t underruns_base_ = 0;

  // Shared with other threads.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
  std::optional<CameraConfig> pending_config_;
  CameraCounters counters_;
  CameraStatus session_status_; // info/geometry/settings/last_error/outage, under mutex_
  std::thread thread_;
  std::shared_ptr<Teardown> teardown_;
  std::thread teardown_thread_;
};

} // namespace polar::camera

#pragma once
// What the owner of a camera chooses (SupervisorOptions) and what it can read back
// (CameraStatus with its CameraCounters), shared by both ways of running the camera:
// in this process (CameraRunner) and in a supervised worker process (WorkerHost).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "camera/aravis_camera.h"
#include "camera/camera_log.h"
#include "camera/camera_state.h"
#include "camera/ptp_settings.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"

namespace polar::camera {

// Where Aravis runs. Thread: in this process (a hostile stream packet that makes Aravis
// abort takes the process with it). Process: in a child process (`polard --camera-worker`)
// that the supervisor restarts when it dies; frames come over shared memory and are
// validated (docs/camera-worker.md).
enum class Isolation { Thread, Process };

struct SupervisorOptions {
  int queue_capacity = 4; // frames waiting for the consumer
  DropPolicy drop_policy = DropPolicy::DropOldest;
  // Longest wait for a buffer before requests and loss are checked again.
  std::chrono::milliseconds poll_interval{50};
  std::chrono::duration<double> initial_backoff{0.25}; // doubles up to reconnect_max_backoff_s
  // stop() waits this long for pending teardowns, then leaves them to process exit.
  std::chrono::milliseconds teardown_grace{3000};
  int max_pending_requests = 16; // more are answered Busy at once
  LogFn log;
  // Every accepted state transition, on the supervisor thread (e.g. for sd_notify STATUS=).
  CameraSession::Observer on_state_change;

  Isolation isolation = Isolation::Thread;
  // Process isolation: the worker's argv (the daemon: {"/proc/self/exe", "--camera-worker"};
  // tests: the built polard). The worker's socket is its fd 3.
  std::vector<std::string> worker_command;
  // The worker's argv[0] (what ps shows); empty: worker_command[0].
  std::string worker_process_name;
  // Process isolation: a worker silent (no status, frame or log) this long is killed and
  // restarted. It sends status every 200 ms, also while it is reopening the camera.
  std::chrono::milliseconds worker_silence_limit{10000};
};

struct CameraCounters {
  std::uint64_t frames_good = 0;       // delivered to the queue
  std::uint64_t frames_incomplete = 0; // missing packets
  std::uint64_t frames_timeout = 0;    // did not complete in time
  std::uint64_t frames_mismatch = 0;   // complete but not of the configured size/format
  std::uint64_t frames_other = 0;      // aborted, wrong packet id, ...
  std::uint64_t frames_dropped = 0;    // good, but the queue was full (see DropPolicy)
  // Of those, dropped before this supervisor's FrameQueue (and its FrameTap) saw them: Process
  // isolation, inside the worker (its queue, or no free shared-memory slot); 0 in Thread.
  std::uint64_t frames_dropped_before_queue = 0;
  std::uint64_t frames_missing = 0;    // ids the camera skipped: sent, never arrived (camera/frame_ids.h)
  std::uint64_t stream_underruns = 0;  // Aravis had no free buffer for a frame
  std::uint64_t losses = 0;            // sessions lost while streaming
  std::uint64_t reconnects = 0;        // sessions that streamed again after a loss
  std::uint64_t open_failures = 0;     // attempts to open the camera that failed
  std::uint64_t pending_teardowns = 0; // lost sessions not yet released
  // Process isolation only (0 otherwise):
  std::uint64_t worker_crashes = 0;  // worker processes that died or were killed (not stop())
  std::uint64_t worker_restarts = 0; // worker processes started after the first
  std::uint64_t frames_rejected = 0; // frames the worker announced that failed validation
};

struct CameraStatus {
  CameraState state = CameraState::Idle;
  double state_seconds = 0.0; // time in the current state
  CameraCounters counters;
  std::string last_error;     // most recent failure (loss reason, open error), empty if none
  std::uint64_t session = 0;  // sessions opened so far
  double last_outage_s = 0.0; // last good frame before the last loss -> first good frame after it
  // Of the current (or last) session:
  std::optional<CameraInfo> info;
  std::optional<FrameGeometry> geometry;
  double exposure_us = 0.0, gain_db = 0.0, frame_rate = 0.0;
  std::optional<double> temperature_c;
  std::optional<PtpReading> ptp; // the camera's PTP state at the last read (once a second); unset: no PTP
};


} // namespace polar::camera

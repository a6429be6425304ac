#pragma once
// Camera frames -> decode -> demosaic on a shared worker pool -> one publisher thread.
//
//   camera supervisor queue (bounded, drop oldest/newest: camera/frame_queue.h)
//     -> intake thread: waits for a free in-flight slot, takes the next frame, decodes it
//     -> worker pool: the FrameDemosaicer the config asks for (demosaic/frame_demosaicer.h:
//        classical, one frame per worker; PFADN, the frame's tiles over all workers),
//        frames overlapping, completions in frame order
//     -> publisher thread: header, ZeroMQ publish, the observer (the web view), pending
//        snapshots, statistics.
// At most max_in_flight frames are between intake and publisher; memory never grows. Frame
// storage is recycled. When processing is slower than the camera ([demosaic] overload):
//   latest (default): latest-frame-wins. The intake takes the NEWEST waiting frame and skips
//     the older ones (counted: skipped_frames), and admits only as many frames as the
//     demosaicer runs at once (PFADN: 1, its tiles use every worker; classical: one per
//     worker), so a frame waits at most about one processing time, and what is published is
//     at most one camera period older than that when processing started.
//   queue: every frame in turn; max_in_flight = workers + 1 and the camera queue
//     ([demosaic] queue_depth) stays full, so each frame also waits for the ones before it;
//     a full camera queue drops by drop_policy (counted: queue_full).
// Frames are published in camera order under both: skipping never reorders.
// The intake also maps each frame's device timestamp to host time (camera/device_clock_mapper.h,
// docs/timing.md): the header's device_time, and status' device_clock.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "camera/camera_supervisor.h"
#include "camera/device_clock_mapper.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"
#include "control/completion.h"
#include "core/polar_planes.h"
#include "core/thread_pool.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/frame_demosaicer.h"
#include "kernels/kernel_set.h"
#include "pipeline/bounded_queue.h"
#include "pipeline/frame_observer.h"
#include "pipeline/frame_waiter.h"
#include "pipeline/latency_window.h"
#include "polar/v1/frame.pb.h"
#include "publish/frame_publisher.h"

namespace polar {

// A frame's device timestamp as host time, and the mapping's resets so far.
struct DeviceClockReading {
  camera::ClockMapping mapping;
  std::uint64_t resets = 0;
  bool ptp = false; // from the camera's PTP time (SOURCE_PTP), not the arrival fit
};
// The wire's DeviceTime (FrameHeader.device_time, StatusReply.device_clock).
void fill_device_time(const DeviceClockReading &reading, v1::DeviceTime &out);

struct PipelineFrame {
  camera::RawFrame raw;
  std::optional<DeviceClockReading> device_time; // unset until the mapping holds
  ImageF mosaic;
  PolarPlanes planes;
  std::chrono::steady_clock::time_point arrival; // on the host (raw.host_timestamp_ns), steady clock
  std::chrono::steady_clock::time_point submitted; // handed to the demosaicer
  Status result; // of decoding + demosaicing
};

struct PipelineStatus {
  std::uint64_t frames_in = 0;       // taken from the camera queue
  std::uint64_t frames_out = 0;      // published
  std::uint64_t processing_errors = 0;
  std::uint64_t publish_errors = 0;
  std::uint64_t snapshots_served = 0;
  std::uint64_t frames_skipped = 0;  // passed over for a newer frame (overload = latest)
  OverloadPolicy overload = OverloadPolicy::Latest;
  double fps_in = 0, fps_out = 0;
  int in_flight = 0;
  int max_in_flight = 0;
  LatencyWindow::Summary latency;    // arrival on the host -> handed to ZeroMQ
  // What one frame costs the pool: from when the pool could start it (submitted, and the
  // frame frames_at_once before it done) to its planes done; waiting behind other frames in
  // the pool does not count.
  LatencyWindow::Summary processing;
  v1::DemosaicInfo demosaic;
  std::optional<DeviceClockReading> device_clock; // at the latest frame taken in
  std::uint64_t last_arrival_ns = 0; // host_timestamp_ns of the latest frame taken in; 0: none yet
};

class FramePipeline {
public:
  // Builds the demosaicer the config asks for, computing with `kernels` (PFADN model
  // loading happens here; errors name the key and the file).
  static Result<std::unique_ptr<FramePipeline>> create(const DaemonConfig &config, const kernels::KernelSet &kernels,
                                                       camera::CameraSupervisor &camera,
                                                       publish::FramePublisher &publisher);
  ~FramePipeline(); // stop()
  FramePipeline(const FramePipeline &) = delete;
  FramePipeline &operator=(const FramePipeline &) = delete;

  // Who else sees every published frame (the web view: pipeline/frame_observer.h), on the
  // publisher thread right after each successful publish; null: nobody. Before start().
  void set_observer(FrameObserver *observer) { observer_ = observer; }

  void start();
  void stop();

  // Completes with the next frame published after this call (full resolution, F32
  // planes, raw mosaic). Thread-safe; bounded by the control server's own limit.
  void request_snapshot(control::Completion<control::SnapshotFrame> done);
  // Offers every frame published from now on to `waiter` until it is done. Thread-safe;
  // the caller bounds how many wait (one trigger at a time).
  void wait_for_frame(std::shared_ptr<FrameWaiter> waiter);

  PipelineStatus status() const;
  // The drop counters of the camera (`counters`) and of the pipeline, as every header and
  // status reply carries them. Under overload = latest a full camera queue dropping its
  // oldest frame is latest-frame-wins at work, like a skip at the intake: both are counted
  // in skipped_frames (queue_full stays 0), so that one number tells what was passed over
  // for a newer frame and queue_full keeps meaning a frame lost to the queue policy.
  void fill_drops(const camera::CameraCounters &counters, v1::DropCounters &drops) const;
  // True while the intake and publisher threads are looping (each checks in at least
  // every few hundred ms, also with no frames): what the systemd watchdog reports.
  bool healthy(std::chrono::steady_clock::duration max_silence = std::chrono::seconds(5)) const;

private:
  FramePipeline(const DaemonConfig &config, camera::CameraSupervisor &camera, publish::FramePublisher &publisher);
  void intake_loop();
  void publisher_loop();
  void process(std::shared_ptr<PipelineFrame> frame);
  void publish(const std::shared_ptr<PipelineFrame> &frame);
  std::shared_ptr<PipelineFrame> acquire_frame();
  v1::FrameHeader header_for(const PipelineFrame &frame) const;
  void map_device_time(PipelineFrame &frame); // the intake thread
  void release_slot();
  void record_processing(std::chrono::steady_clock::time_point submitted, bool ok);
  Status add_confidence(PipelineFrame &frame) const; // the planes [publish] planes asks for

  DaemonConfig config_;
  camera::CameraSupervisor &camera_;
  publish::FramePublisher &publisher_;
  std::shared_ptr<ThreadPool> pool_;
  std::unique_ptr<FrameDemosaicer> demosaicer_; // runs on pool_
  v1::DemosaicInfo demosaic_info_;
  const OverloadPolicy overload_;
  int max_in_flight_; // set by create() once the demosaicer is known; at most done_'s capacity
  std::size_t frames_at_once_ = 1; // frames the demosaicer runs side by side (see latest_in_flight)
  std::mutex done_times_mutex_;
  std::deque<std::chrono::steady_clock::time_point> done_times_; // the last frames_at_once_ completions

  BoundedQueue<std::shared_ptr<PipelineFrame>> done_; // never full: at most max_in_flight_ frames are in flight
  mutable std::mutex slots_mutex_;
  std::condition_variable slot_free_;
  int in_flight_ = 0;

  struct Recycler;
  std::shared_ptr<Recycler> recycler_;
  // The confidence planes [publish] planes lists (demosaic/confidence_planes.h).
  const bool want_validity_, want_sigma_;
  const ConfidenceCalibration confidence_calibration_;

  std::mutex snapshot_mutex_;
  std::vector<control::Completion<control::SnapshotFrame>> snapshots_;
  std::vector<std::shared_ptr<FrameWaiter>> waiters_; // under snapshot_mutex_
  FrameObserver *observer_ = nullptr; // set before start(), read by the publisher thread only

  std::atomic<bool> stopping_{false};
  std::atomic<std::int64_t> intake_heartbeat_{0}, publisher_heartbeat_{0};
  std::atomic<std::uint64_t> frames_in_{0}, frames_out_{0}, processing_errors_{0}, publish_errors_{0},
      snapshots_served_{0}, frames_skipped_{0}, last_arrival_ns_{0};
  LatencyWindow latency_, processing_;
  RateMeter rate_in_, rate_out_;
  camera::DeviceClockMapper device_clock_; // the intake thread's
  mutable std::mutex device_clock_mutex_;
  std::optional<DeviceClockReading> device_clock_latest_;
  std::thread intake_, publisher_thread_;
};

} // namespace polar

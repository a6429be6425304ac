#pragma once
// Camera frames -> decode -> demosaic on a shared worker pool -> one publisher thread.
//
//   camera supervisor queue (bounded, drop oldest/newest: camera/frame_queue.h)
//     -> intake thread: waits for a free in-flight slot, takes the next frame, decodes it
//     -> worker pool: the FrameDemosaicer the config asks for (demosaic/frame_demosaicer.h:
//        classical, one frame per worker; PFADN, the frame's tiles over all workers),
//        frames overlapping, completions in frame order
//     -> publisher thread: header, ZeroMQ publish, pending snapshots, statistics.
// At most max_in_flight frames are between intake and publisher, so when processing is
// slower than the camera the camera queue overflows and its drop policy applies (counted);
// memory never grows. Frame storage is recycled.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "camera/camera_supervisor.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"
#include "control/completion.h"
#include "core/polar_planes.h"
#include "core/thread_pool.h"
#include "demosaic/frame_demosaicer.h"
#include "kernels/kernel_set.h"
#include "pipeline/bounded_queue.h"
#include "pipeline/latency_window.h"
#include "polar/v1/frame.pb.h"
#include "publish/frame_publisher.h"

namespace polar {

struct PipelineFrame {
  camera::RawFrame raw;
  ImageF mosaic;
  PolarPlanes planes;
  std::chrono::steady_clock::time_point arrival;
  Status result; // of decoding + demosaicing
};

struct PipelineStatus {
  std::uint64_t frames_in = 0;       // taken from the camera queue
  std::uint64_t frames_out = 0;      // published
  std::uint64_t processing_errors = 0;
  std::uint64_t publish_errors = 0;
  std::uint64_t snapshots_served = 0;
  double fps_in = 0, fps_out = 0;
  int in_flight = 0;
  int max_in_flight = 0;
  LatencyWindow::Summary latency; // arrival on the host -> handed to ZeroMQ
  v1::DemosaicInfo demosaic;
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

  void start();
  void stop();

  // Completes with the next frame published after this call (full resolution, F32
  // planes, raw mosaic). Thread-safe; bounded by the control server's own limit.
  void request_snapshot(control::Completion<control::SnapshotFrame> done);

  PipelineStatus status() const;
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
  void release_slot();

  DaemonConfig config_;
  camera::CameraSupervisor &camera_;
  publish::FramePublisher &publisher_;
  std::shared_ptr<ThreadPool> pool_;
  std::unique_ptr<FrameDemosaicer> demosaicer_; // runs on pool_
  v1::DemosaicInfo demosaic_info_;
  const int max_in_flight_;

  BoundedQueue<std::shared_ptr<PipelineFrame>> done_; // never full: at most max_in_flight_ frames are in flight
  mutable std::mutex slots_mutex_;
  std::condition_variable slot_free_;
  int in_flight_ = 0;

  struct Recycler;
  std::shared_ptr<Recycler> recycler_;

  std::mutex snapshot_mutex_;
  std::vector<control::Completion<control::SnapshotFrame>> snapshots_;

  std::atomic<bool> stopping_{false};
  std::atomic<std::int64_t> intake_heartbeat_{0}, publisher_heartbeat_{0};
  std::atomic<std::uint64_t> frames_in_{0}, frames_out_{0}, processing_errors_{0}, publish_errors_{0},
      snapshots_served_{0};
  LatencyWindow latency_;
  RateMeter rate_in_, rate_out_;
  std::thread intake_, publisher_thread_;
};

} // namespace polar

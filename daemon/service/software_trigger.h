#pragma once
// TriggerRequest (control.proto): fires the camera's TriggerSoftware at the requested host
// time and answers with the first frame published after it, header.trigger set. One trigger
// at a time per camera, so that "the first frame after it" is its frame: in software trigger
// mode the camera sends no other.
//
// Threads: fire() and note_expired() on the control server thread; "polar-trigger" waits for
// the scheduled time and sends the command (the camera's answer comes on the camera's
// thread); the frame comes on the pipeline's publisher thread.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "camera/camera_supervisor.h"
#include "config/daemon_config.h"
#include "control/completion.h"
#include "pipeline/frame_pipeline.h"

namespace polar {

class TriggerWait;

class SoftwareTrigger {
public:
  // How far ahead a trigger may be scheduled, and how late it may come (control.proto).
  static constexpr std::uint64_t kMaxAheadNs = 10'000'000'000ull;
  static constexpr std::uint64_t kMaxLateNs = 1'000'000'000ull;

  SoftwareTrigger(camera::CameraSupervisor &camera, FramePipeline &pipeline);
  ~SoftwareTrigger(); // a trigger not fired yet is answered UNAVAILABLE
  SoftwareTrigger(const SoftwareTrigger &) = delete;
  SoftwareTrigger &operator=(const SoftwareTrigger &) = delete;

  // `trigger`: the [camera] trigger in effect. Refusals (answered at once): FAILED_PRECONDITION
  // unless software, UNAVAILABLE unless the camera streams, INVALID_VALUE for at_host_ns too far
  // ahead or too late, BUSY while the previous trigger waits for its frame.
  void fire(const v1::TriggerRequest &request, const TriggerConfig &trigger,
            control::Completion<control::SnapshotFrame> done);
  // The control server gave up on a trigger's frame (its deadline passed).
  void note_expired() { ++missed_; }

  struct Counters {
    std::uint64_t sent = 0, answered = 0, missed = 0;
  };
  Counters counters() const { return {sent_.load(), answered_.load(), missed_.load()}; }

private:
  void run();
  void send(const std::shared_ptr<TriggerWait> &wait);

  camera::CameraSupervisor &camera_;
  FramePipeline &pipeline_;
  std::atomic<std::uint64_t> sent_{0}, answered_{0}, missed_{0};

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::shared_ptr<TriggerWait> current_;   // the last trigger accepted (busy until it is done)
  std::shared_ptr<TriggerWait> scheduled_; // accepted, not sent yet
  std::uint64_t scheduled_at_ns_ = 0;      // CLOCK_REALTIME; 0: at once
  std::thread thread_;
};

} // namespace polar

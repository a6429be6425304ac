#include "service/software_trigger.h"

#include <pthread.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "core/clock.h"
#include "service/feature_errors.h"

namespace polar {

// One trigger's wait for its frame. The frame may be published before the camera's
// acknowledgement of the command reaches polard (they travel on different sockets); it is
// then kept until the acknowledgement, so that header.trigger is complete.
class TriggerWait final : public FrameWaiter {
public:
  TriggerWait(control::Completion<control::SnapshotFrame> done, v1::TriggerInfo info,
              std::atomic<std::uint64_t> &answered)
      : trigger_id_(info.trigger_id()), done_(std::move(done)), info_(std::move(info)), answered_(answered) {}

  std::uint64_t trigger_id() const { return trigger_id_; }

  void issued(std::uint64_t ns) {
    std::lock_guard lock(mutex_);
    info_.set_issued_ns(ns);
  }
  void acknowledged(std::uint64_t ns) {
    std::lock_guard lock(mutex_);
    info_.set_acknowledged_ns(ns);
    if (frame_)
      answer();
  }
  void fail(control::ControlError error) {
    std::lock_guard lock(mutex_);
    if (!done_)
      return;
    (*done_)(std::move(error));
    done_.reset();
  }

  bool offer(const v1::FrameHeader &header, const publish::PlaneSource &source) override {
    std::lock_guard lock(mutex_);
    if (!done_ || done_->expired())
      return true;
    // A frame that arrived before the command was sent is not this trigger's.
    if (header.host_timestamp_ns() < info_.issued_ns())
      return false;
    frame_ = control::SnapshotFrame{header, source};
    if (info_.acknowledged_ns() != 0)
      answer();
    return true;
  }
  bool finished() const override {
    std::lock_guard lock(mutex_);
    return !done_ || done_->expired();
  }

private:
  void answer() { // under mutex_, with frame_ set
    if (!done_)
      return;
    *frame_->header.mutable_trigger() = info_;
    (*done_)(std::move(*frame_));
    done_.reset();
    frame_.reset();
    ++answered_;
  }

  const std::uint64_t trigger_id_;
  mutable std::mutex mutex_;
  std::optional<control::Completion<control::SnapshotFrame>> done_; // empty once answered
  v1::TriggerInfo info_;
  std::optional<control::SnapshotFrame> frame_;
  std::atomic<std::uint64_t> &answered_;
};

namespace {

std::string seconds_text(std::uint64_t ns) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f s", double(ns) * 1e-9);
  return text;
}

} // namespace

SoftwareTrigger::SoftwareTrigger(camera::CameraSupervisor &camera, FramePipeline &pipeline)
    : camera_(camera), pipeline_(pipeline), thread_([this] { run(); }) {}

SoftwareTrigger::~SoftwareTrigger() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  if (scheduled_)
    scheduled_->fail({v1::ERROR_CODE_UNAVAILABLE, "polard is stopping; the trigger was not fired", "trigger"});
}

void SoftwareTrigger::fire(const v1::TriggerRequest &request, const TriggerConfig &trigger,
                           control::Completion<control::SnapshotFrame> done) {
  if (trigger.mode != TriggerMode::Software) {
    std::string why = "[camera] trigger is " + std::string(trigger_mode_name(trigger.mode));
    why += trigger.mode == TriggerMode::Hardware
               ? ": frames start on the camera's " + trigger.line + " (" + trigger.activation + ")"
               : ": the camera free-runs";
    return done(control::ControlError{v1::ERROR_CODE_FAILED_PRECONDITION,
                                      why + "; a TriggerRequest needs [camera] trigger = software", "trigger"});
  }
  const camera::CameraStatus cam = camera_.status();
  if (cam.state != camera::CameraState::Streaming)
    return done(control::ControlError{
        v1::ERROR_CODE_UNAVAILABLE,
        "the camera is " + std::string(camera::camera_state_name(cam.state)) +
            (cam.last_error.empty() ? std::string() : " (" + cam.last_error + ")") + "; the trigger was not fired",
        "trigger"});
  const std::uint64_t now = realtime_ns(), at = request.at_host_ns();
  if (at > now + kMaxAheadNs)
    return done(control::ControlError{v1::ERROR_CODE_INVALID_VALUE,
                                      "trigger.at_host_ns is " + seconds_text(at - now) +
                                          " ahead; accepted: 0 (at once) or a time at most 10 s ahead",
                                      "trigger.at_host_ns"});
  if (at != 0 && at + kMaxLateNs < now)
    return done(control::ControlError{v1::ERROR_CODE_INVALID_VALUE,
                                      "trigger.at_host_ns is " + seconds_text(now - at) +
                                          " in the past; accepted: 0 (at once) or a time at most 1 s past",
                                      "trigger.at_host_ns"});
  std::lock_guard lock(mutex_);
  if (current_ && !current_->finished())
    return done(control::ControlError{v1::ERROR_CODE_BUSY,
                                      "trigger " + std::to_string(current_->trigger_id()) +
                                          " of this camera is still waiting for its frame; one trigger at a time",
                                      "trigger"});
  v1::TriggerInfo info;
  info.set_trigger_id(request.trigger_id());
  info.set_scheduled_ns(at);
  current_ = std::make_shared<TriggerWait>(std::move(done), std::move(info), answered_);
  scheduled_ = current_;
  scheduled_at_ns_ = at;
  wake_.notify_all();
}

void SoftwareTrigger::run() {
  pthread_setname_np(pthread_self(), "polar-trigger");
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || scheduled_; });
    if (stop_)
      return;
    // system_clock is CLOCK_REALTIME, the clock at_host_ns is on.
    const auto at = std::chrono::system_clock::time_point(
        std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(scheduled_at_ns_)));
    if (wake_.wait_until(lock, at, [&] { return stop_; }))
      return;
    std::shared_ptr<TriggerWait> wait = std::move(scheduled_);
    scheduled_.reset();
    lock.unlock();
    send(wait);
    lock.lock();
  }
}

void SoftwareTrigger::send(const std::shared_ptr<TriggerWait> &wait) {
  if (wait->finished()) // its client gave up while it was scheduled
    return;
  wait->issued(realtime_ns());
  pipeline_.wait_for_frame(wait);
  ++sent_;
  camera_.set_feature("TriggerSoftware", true, [wait](camera::FeatureResult<camera::FeatureValue> result) {
    if (camera::is_error(result))
      return wait->fail(to_control_error(camera::error_of(result)));
    wait->acknowledged(realtime_ns());
  });
}

} // namespace polar

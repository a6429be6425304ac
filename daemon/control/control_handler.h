#pragma once
// The daemon side of the control socket: what the ControlServer calls for each request
// that passed the shape checks (control/request_checks.h).
#include <chrono>
#include <string>

#include "control/completion.h"
#include "polar/v1/control.pb.h"

namespace polar::control {

// All methods are called on the server thread, one at a time. They must return promptly
// (no camera I/O that can block for long, no waiting for frames): status() answers from
// counters; the others either answer at once through the Completion or keep it and
// answer later from the thread that has the result. Exceptions are answered as INTERNAL.
class ControlHandler {
public:
  virtual ~ControlHandler() = default;

  virtual v1::StatusReply status() = 0;
  // names: 1..64 GenICam identifiers of <= 256 bytes each (checked). The allow-list is the
  // handler's: an unknown name fails the whole request with UNKNOWN_FEATURE.
  virtual void get_features(const v1::GetFeatureRequest &request, Completion<v1::GetFeatureReply> done) = 0;
  // name: an identifier; value: set, string <= 4096 bytes, floats finite (checked).
  virtual void set_feature(const v1::SetFeatureRequest &request, Completion<v1::SetFeatureReply> done) = 0;
  virtual void reload_config(const v1::ReloadConfigRequest &request, Completion<v1::ReloadConfigReply> done) = 0;
  // The daemon-side recorder (issue 19). name: a file name (check_start_recording); what it
  // may create, where, and whether one runs already is the handler's. A handler without a
  // recorder answers UNSUPPORTED.
  virtual void start_recording(const v1::StartRecordingRequest &, Completion<v1::StartRecordingReply> done) {
    done(ControlError{v1::ERROR_CODE_UNSUPPORTED, "this daemon does not record", "start_recording"});
  }
  virtual void stop_recording(const v1::StopRecordingRequest &, Completion<v1::StopRecordingReply> done) {
    done(ControlError{v1::ERROR_CODE_UNSUPPORTED, "this daemon does not record", "stop_recording"});
  }
  // Complete with the next complete frame after this call. done.snapshot_planes() says
  // which planes the client wants; the request's timeout is done.deadline().
  virtual void snapshot(Completion<SnapshotFrame> done) = 0;
  // The Error a snapshot that got no frame before its deadline is answered with, `timeout`
  // being its timeout: by default TIMEOUT; the daemon says UNAVAILABLE, naming the camera
  // state, when the camera was not streaming at the deadline.
  virtual ControlError snapshot_expired(std::chrono::milliseconds timeout) {
    return {v1::ERROR_CODE_TIMEOUT,
            "no complete frame arrived before snapshot.timeout_ms (" + std::to_string(timeout.count()) + " ms)", ""};
  }
  // A TriggerRequest (control.proto): fire the camera's software trigger at
  // request.at_host_ns and complete with the first frame after it, header.trigger set.
  // done.deadline() runs from at_host_ns. A handler without triggers answers UNSUPPORTED.
  virtual void trigger(const v1::TriggerRequest &, Completion<SnapshotFrame> done) {
    done(ControlError{v1::ERROR_CODE_UNSUPPORTED, "this daemon does not trigger cameras", "trigger"});
  }
  // As snapshot_expired, for a trigger whose frame did not come.
  virtual ControlError trigger_expired(std::chrono::milliseconds timeout) {
    return {v1::ERROR_CODE_TIMEOUT,
            "no frame arrived within trigger.timeout_ms (" + std::to_string(timeout.count()) + " ms) of the trigger",
            ""};
  }
};

} // namespace polar::control

#pragma once
// polard's own recorder (issue 19; the start_recording / stop_recording requests): every good
// frame the camera delivers, tapped before the frame queue (camera/frame_tap.h) — so at sensor
// rate, ahead of the demosaic queue, and also the frames overload = latest skips — as sensor
// codes (core/sensor_codes.h) into an HDF5 recording (recording/recording_file.h), written by
// recording::FrameRecorder's thread behind a bounded queue ([record] queue_frames).
//
// Files go into [record] directory only: a request names a file, never a path (control/
// request_checks.h, is_recording_name), that must not exist; RecordingWriter::create refuses
// an existing one. One recording at a time.
//
// Threads: start(), stop() and status() on the control server's thread (start creates the
// file, which is quick; stop answers later); the tap on the camera's delivery thread (decodes
// into a recycled buffer and offers it, never waits for the disk); one "polar-rec-end" thread
// per recording that waits for its end (a stop request, max_frames, max_seconds, a write
// error, a change of the camera's geometry, shutdown), notes the frames the camera lost
// upstream meanwhile, finishes the file and answers the stop requests.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "camera/camera_supervisor.h"
#include "config/daemon_config.h"
#include "control/completion.h"
#include "polar/v1/control.pb.h"
#include "recording/frame_recorder.h"

namespace polar {

class FrameRecording {
public:
  // `config_text`: what the recordings keep as their root attribute "config".
  FrameRecording(camera::CameraSupervisor &camera, RecordConfig config, std::string config_text);
  ~FrameRecording(); // shutdown()
  FrameRecording(const FrameRecording &) = delete;
  FrameRecording &operator=(const FrameRecording &) = delete;

  // The [record] keys (and config text) of the next recording (a reload); a running one keeps its own.
  void reconfigure(RecordConfig config, std::string config_text);
  // Creates the file and starts recording. Errors: UNAVAILABLE (no [record] directory, or it
  // is not usable now; the camera is not streaming), INVALID_VALUE (the file exists, a bad
  // compression), BUSY (a recording runs or is being finished).
  control::ControlResult<v1::StartRecordingReply> start(const v1::StartRecordingRequest &request);
  // Ends the running recording; `done` gets the final figures once the file is closed (from
  // the end thread), or, when writing the queued frames takes until shortly before its
  // deadline, the figures so far (active still true, ended_by "stopped"). None running:
  // UNAVAILABLE.
  void stop(control::Completion<v1::StopRecordingReply> done);
  // The running recording, else the last one since start; nullopt if none was started.
  std::optional<v1::RecordingStatus> status() const;
  // Ends a running recording ("shutdown") and waits until its file is closed.
  void shutdown();

private:
  struct Session;
  void on_frame(Session &s, const camera::RawFrame &frame); // the camera's delivery thread
  void run_end(std::shared_ptr<Session> s);                 // "polar-rec-end"
  v1::RecordingStatus status_of(const Session &s) const;    // mutex_ held
  void join_finished();

  camera::CameraSupervisor &camera_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  RecordConfig config_;
  std::string config_text_;
  std::shared_ptr<Session> session_; // the running or the last recording
  std::thread end_thread_;
};

} // namespace polar

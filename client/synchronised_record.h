#pragma once
// polarctl record --trigger: a synchronised recording of one camera or several. N captures,
// one every --interval: for each, one trigger id (the run's base + the capture's index) and one
// at_host_ns for every daemon, TriggerRequests for the raw plane only sent concurrently
// (trigger_all(), synchronised_snapshot.h), and each camera's raw frame appended to
// DIR/<serial>.h5 (one polard recording per camera, recording/recording_file.h, through
// recording::FrameRecorder); DIR/manifest.json lists every capture as capture_manifest.h does
// for one (the trigger id is kept there only: a FrameRecord has no field for it).
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "capture_manifest.h"
#include "daemon_target.h"
#include "recording/recording_file.h"

namespace polarctl {

struct SyncRecordOptions {
  std::string dir;
  std::uint64_t captures = 0;
  std::chrono::milliseconds interval{500};  // from one capture's start to the next's, at least
  std::chrono::milliseconds margin{100};    // at_host_ns = now + margin when a capture starts
  std::chrono::milliseconds timeout{5000};  // the trigger's timeout (from at_host_ns)
  std::uint64_t first_trigger_id = 1;       // capture k (0-based) gets first_trigger_id + k
  polar::recording::Compression compression;
  bool progress = false; // a progress line on stderr (a terminal)
};

// One daemon of the run and its recording.
struct RecordedCamera {
  std::string serial;   // from its first frame; --serial, or the endpoint, until then
  std::string endpoint;
  std::string file;     // the name of its recording in DIR; "" while it has delivered nothing
  std::uint64_t frames = 0;
};

// DIR/manifest.json of a synchronised recording.
struct RecordManifest {
  std::uint64_t captures_requested = 0;
  double interval_s = 0;
  bool interrupted = false; // stopped by a signal before captures_requested
  std::vector<RecordedCamera> cameras;  // one per daemon, in the order given
  std::vector<CaptureManifest> captures; // in order; each camera's "file" is its recording
};

// Pretty-printed JSON object, ending with a newline:
//   captures_requested, captures_made, interval_s, interrupted,
//   cameras: [{serial, endpoint, file | null, frames}],
//   captures: [{capture (1, 2, ...), then manifest_json()'s fields, "file" for "directory"}],
//   missed_captures: the number of captures any camera missed
std::string record_manifest_json(const RecordManifest &manifest);

// Records; 0 when every camera delivered every capture, 1 when any capture missed a camera
// (named on stderr and in the manifest), on a signal before the last capture, or when a file
// could not be written.
int synchronised_record(const std::vector<DaemonTarget> &targets, const SyncRecordOptions &options);

} // namespace polarctl

#pragma once
// polarctl record -o REC.h5: polard's raw plane into an HDF5 recording (docs/recording.md)
// through recording::FrameRecorder, so the receiving loop never waits on the disk: frames the
// writer cannot take are counted and written into the file as losses, like sequence gaps.
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "frame_subscriber.h"
#include "recorded_frame.h"
#include "recording/recording_file.h"

namespace polarctl {

// True for an -o that names an HDF5 recording (ends .h5 or .hdf5) rather than a directory.
bool is_hdf5_output(const std::string &path);

// A published frame's header as its recording's /frames row; `lost_before`: frames lost just
// before it (sequence gaps, the writer's queue).
polar::recording::FrameRecord frame_record(const polar::v1::FrameHeader &header, std::uint64_t lost_before = 0);
// What a recording's first frame says the file holds: one camera, one format and size.
polar::recording::RecordingInfo recording_info(const polar::v1::FrameHeader &header, const RawCodes &codes,
                                               std::string source, const polar::recording::Compression &compression);

// A published plane kept beside the mosaic in /planes/<name> (--planes).
struct RecordedPlane {
  std::string name; // the [publish] planes spelling (config_summary.h plane_name), also the dataset name
  polar::v1::PlaneKind kind = polar::v1::PLANE_KIND_UNSPECIFIED;
};

struct Hdf5RecordOptions {
  std::string path;
  std::optional<long> frames;     // stop after this many frames in the file
  std::optional<double> seconds;  // or after this long from the first frame; neither: until Ctrl-C
  polar::recording::Compression compression;
  std::size_t queue_frames = 32;
  std::chrono::milliseconds timeout{5000}; // longest wait for each frame
  std::string config;                      // polard's effective config, kept in the file
  bool progress = false;                   // a progress line on stderr (a terminal)
  // Published planes to store as float32 physical values, each the raw mosaic's size (a frame
  // whose plane is another size stops the recording with a message saying so).
  std::vector<RecordedPlane> planes;
};

// Records until the limit, a signal (the file is then marked incomplete) or an error. Exit status:
// 0 recorded (or stopped by a signal when no limit was given), 1 failure.
int record_to_hdf5(const Hdf5RecordOptions &options, FrameSubscriber &subscriber, const std::string &topic);

} // namespace polarctl

#pragma once
// polarctl record -o REC.h5: polard's raw plane into an HDF5 recording (docs/recording.md)
// through recording::FrameRecorder, so the receiving loop never waits on the disk: frames the
// writer cannot take are counted and written into the file as losses, like sequence gaps.
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

#include "frame_subscriber.h"
#include "recording/recording_file.h"

namespace polarctl {

// True for an -o that names an HDF5 recording (ends .h5 or .hdf5) rather than a directory.
bool is_hdf5_output(const std::string &path);

struct Hdf5RecordOptions {
  std::string path;
  std::optional<long> frames;     // stop after this many frames in the file
  std::optional<double> seconds;  // or after this long from the first frame; neither: until Ctrl-C
  polar::recording::Compression compression;
  std::size_t queue_frames = 32;
  std::chrono::milliseconds timeout{5000}; // longest wait for each frame
  std::string config;                      // polard's effective config, kept in the file
  bool progress = false;                   // a progress line on stderr (a terminal)
};

// Records until the limit, a signal (the file is then marked incomplete) or an error. Exit status:
// 0 recorded (or stopped by a signal when no limit was given), 1 failure.
int record_to_hdf5(const Hdf5RecordOptions &options, FrameSubscriber &subscriber, const std::string &topic);

} // namespace polarctl

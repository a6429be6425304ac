#pragma once
// Where polarctl demosaic's batch mode takes its frames from (README, "Batch reprocessing"):
// a polard recording (REC.h5, daemon/recording/recording_file.h) or a directory of raw mosaic
// image files, either polarctl record's recorded-frame layout (DIR/frameNNNNNN/mosaic.png +
// meta.json, client/recorded_frame.h) or plain 8/16-bit PNG/TIFF files, in name order. Every
// source gives sensor codes and a /frames row per frame, so that any of them can become an
// output recording with the same layout.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/image_header.h"
#include "core/mosaic_phase.h"
#include "core/status.h"
#include "recording/recording_file.h"

namespace polarctl {

// One input frame: its sensor codes (width*height, 0 .. 2^pixel_bits - 1) and its metadata.
struct BatchFrame {
  polar::recording::FrameRecord record;
  std::vector<std::uint16_t> codes;
};

class BatchSource {
public:
  virtual ~BatchSource() = default;
  // What is the same for every frame: size, pixel_bits, camera, config (planes: none).
  virtual const polar::recording::RecordingInfo &info() const = 0;
  virtual std::uint64_t frames() const = 0;
  // The input's losses (a recording's /losses rows; none for image files).
  virtual std::vector<polar::recording::LossRecord> losses() const = 0;
  // A short name of frame `index` for messages and directory outputs ("frame000001", a file stem).
  virtual std::string frame_name(std::uint64_t index) const = 0;
  // Reads frame `index` into `frame` (its codes resized). The error names the file and frame.
  // Safe to call from one thread other than the one that opened the source.
  virtual polar::Status read(std::uint64_t index, BatchFrame &frame) const = 0;
};

struct BatchSourceOptions {
  // Image files: significant bits of a 16-bit file (0: the container's: 8 or 16) and the
  // mosaic phase (a recorded frame's meta.json overrides both). Recordings carry their own.
  int bits = 0;
  polar::MosaicPhase phase{};
  polar::ImageLimits limits{};
};

// A path ending .h5/.hdf5 is a recording; a directory is a directory of image files (the
// recorded-frame layout if it has frameNNNNNN/mosaic.png entries). The error names the path
// and what was wrong (missing, empty directory, mixed sizes, a file that is not a mosaic).
polar::Result<std::unique_ptr<BatchSource>> open_batch_source(const std::string &path,
                                                              const BatchSourceOptions &options);

// True for names polarctl treats as recordings: "*.h5", "*.hdf5".
bool is_recording_path(const std::string &path);

} // namespace polarctl

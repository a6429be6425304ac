#pragma once
// polarctl demosaic --input REC.h5|DIR --output OUT.h5|DIR: batch reprocessing of a
// recording or a directory of raw mosaics (README, "Batch reprocessing"); the single-file
// mode stays in demosaic_command.cpp, which parses the options of both and calls this.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/image_header.h"
#include "core/mosaic_phase.h"
#include "demosaic/demosaic_settings.h"
#include "demosaic_confidence.h"

namespace polarctl {

struct BatchCommand {
  std::string input, output;
  polar::DemosaicSettings settings;
  int bits = 0;                  // image files only
  polar::MosaicPhase phase{};    // image files only
  polar::ImageLimits limits{};   // image files only
  std::string compression;       // empty: the input recording's (none for image files)
  std::string planes = "s0,aolp,dolp"; // validity, aolp_sigma among them: the confidence planes
  // The noise model of the confidence planes (none: its defaults at each frame's gain, with the
  // method's calibration).
  std::optional<DemosaicConfidence> confidence;
  bool overwrite = false;
  std::uint64_t max_frames = 0;  // 0: all
  std::uint64_t progress_every = 10;
};

// Runs it; messages to stderr, the summary to stdout. Exit status as commands.h: 0 also
// when stopped by SIGINT/SIGTERM or --max-frames (the output is resumable), 1 on an error.
int run_batch_command(const BatchCommand &command);

} // namespace polarctl

#pragma once
// Reading raw mosaics from image files and writing float planes, for offline work
// (polarctl demosaic, record/replay, tests). Units as docs/architecture.md ("Units"): a mosaic is
// normalised to [0,1] of full scale.
#include <string>

#include "core/image.h"
#include "core/status.h"

namespace polar {

struct MosaicFileOptions {
  // Significant bits of a 16-bit file (e.g. 12 for a Mono12 capture stored in 16-bit PNG);
  // 0 means the container's full scale (8-bit: 255, 16-bit: 65535). Float files are
  // taken as already normalised.
  int bits = 0;
};

// Reads a single-channel 8-bit or 16-bit PNG/TIFF, or a 32-bit float TIFF. The error names
// the file and what was wrong (missing, unreadable, colour, wrong depth, odd size, values
// above the declared bits).
Result<ImageF> read_mosaic_file(const std::string &path, const MosaicFileOptions &options = {});

// Writes a plane as a 32-bit float single-channel TIFF.
Status write_float_tiff(const std::string &path, const ImageF &plane);
// Reads a 32-bit float single-channel TIFF (ground truth, golden outputs).
Result<ImageF> read_float_tiff(const std::string &path);

} // namespace polar

#pragma once
// Reading raw mosaics from image files and writing float planes, for offline work
// (polarctl demosaic, record/replay, tests). Units as docs/architecture.md ("Units"): a mosaic is
// normalised to [0,1] of full scale.
#include <string>

#include <cstdint>
#include <span>
#include <vector>

#include "core/image.h"
#include "core/image_header.h"
#include "core/status.h"

namespace polar {

struct MosaicFileOptions {
  // Significant bits of a 16-bit file (e.g. 12 for a Mono12 capture stored in 16-bit PNG);
  // 0 means the container's full scale (8-bit: 255, 16-bit: 65535). Float files are
  // taken as already normalised.
  int bits = 0;
  // The pixel cap, checked from the file's header before anything is decoded
  // (core/image_header.h).
  ImageLimits limits{};
};

// Reads a single-channel 8-bit or 16-bit PNG/TIFF, or a 32-bit float TIFF. The header is
// read first (core/image_header.h): a file that is not PNG or TIFF, declares more pixels
// than options.limits allow, or declares more than one channel is refused before decoding.
// The error names the file and what was wrong (missing, unreadable, too large, colour,
// wrong depth, odd size, values above the declared bits).
Result<ImageF> read_mosaic_file(const std::string &path, const MosaicFileOptions &options = {});
// The same checks and decode on a file's bytes held in memory; `origin` names it in
// messages (fuzz/mosaic_file_fuzz.cpp feeds it arbitrary bytes).
Result<ImageF> decode_mosaic(std::span<const std::uint8_t> bytes, const std::string &origin,
                             const MosaicFileOptions &options = {});

// A plane as the bytes of a 32-bit float single-channel TIFF.
Result<std::vector<std::uint8_t>> encode_float_tiff(const ImageF &plane);
// An 8-bit plane (a bitmask such as the validity plane) as the bytes of a grayscale PNG,
// values unscaled.
Result<std::vector<std::uint8_t>> encode_u8_png(const ImageU8 &plane);
// Writes a plane as a 32-bit float single-channel TIFF, to a temporary name renamed into
// place (core/staged_files.h): a failed write leaves no file at `path`.
Status write_float_tiff(const std::string &path, const ImageF &plane);
// Reads a 32-bit float single-channel TIFF (ground truth, golden outputs), with the same
// header checks and cap as read_mosaic_file.
Result<ImageF> read_float_tiff(const std::string &path, const ImageLimits &limits = {});

} // namespace polar

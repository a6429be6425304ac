#pragma once
// The files of one snapshot, as polarctl snapshot writes them to a directory and the web
// view's /snapshot.zip holds them (README, "Snapshots"): raw.png (16-bit sensor codes),
// intensity/aolp/dolp/s1/s2/aolp_sigma.tiff (32-bit float) for the planes present,
// validity.png (8-bit, the bits of docs/confidence.md) when present, the four preview PNGs
// (views/preview_images.h) when s0, aolp and dolp are present, and metadata.json (the frame
// header as JSON, .proto field names).
#include <optional>

#include "core/image.h"
#include "core/polar_planes.h"
#include "core/status.h"
#include "polar/v1/frame.pb.h"
#include "views/encoded_files.h"

namespace polar::views {

struct SnapshotImages {
  v1::FrameHeader header;
  PolarPlanes planes;               // an empty plane is absent
  std::optional<ImageU16> raw_codes; // the mosaic as the camera's sensor codes
};

// In the order above; an error (a plane that will not encode) names the file.
Result<EncodedFiles> snapshot_files(const SnapshotImages &images);

} // namespace polar::views

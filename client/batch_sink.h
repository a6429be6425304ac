#pragma once
// Where polarctl demosaic's batch mode puts its results: an output recording (OUT.h5: the
// input's /mosaic and /frames rows copied, the planes (s0, aolp, dolp unless --planes says
// otherwise) under /planes, the settings in the config attribute) or a directory (one
// subdirectory per frame with intensity.tiff, aolp.tiff, dolp.tiff, and validity.png /
// aolp_sigma.tiff when asked for). Both are resumable: a rerun with the same
// arguments continues after the last complete frame (RecordingWriter::resume; for a
// directory, the frames whose files are all in place), --overwrite starts over.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "batch_source.h"
#include "core/polar_planes.h"
#include "core/status.h"

namespace polarctl {

class BatchSink {
public:
  virtual ~BatchSink() = default;
  // Frames already in the output (from an earlier run); the batch continues after them.
  virtual std::uint64_t frames_done() const = 0;
  // True when an earlier run finished the output (nothing to do).
  virtual bool complete() const = 0;
  // Frame `index` of the source and its planes, in index order from frames_done().
  virtual polar::Status write(std::uint64_t index, const BatchFrame &frame, const polar::PolarPlanes &planes) = 0;
  // Ends the run; `complete` when every input frame is in the output.
  virtual polar::Status finish(bool complete) = 0;
};

// The planes an output holds by default, and every name --planes accepts (core/polar_planes.h;
// validity and aolp_sigma are the confidence planes of docs/confidence.md).
inline const std::vector<std::string> kDefaultBatchPlanes = {"s0", "aolp", "dolp"};
inline constexpr const char *kBatchPlaneNames = "s0, s1, s2, aolp, dolp, validity, aolp_sigma";
// "aolp,dolp" -> {"aolp", "dolp"}; the error names the value, a duplicate or an unknown name
// and the accepted ones.
polar::Result<std::vector<std::string>> parse_batch_planes(const std::string &text);
// True for validity and aolp_sigma: planes the demosaicer does not make (compute_confidence does).
bool is_confidence_plane(const std::string &name);
// The float plane of `planes` called `name` (one of kBatchPlaneNames but validity, which is
// planes.validity, uint8).
const polar::ImageF &batch_plane(const polar::PolarPlanes &planes, const std::string &name);

struct BatchSinkOptions {
  // What each frame's output holds: /planes/<name> of OUT.h5 (validity as uint8), or
  // <name>.tiff of a directory output (s0 as intensity.tiff, validity as validity.png, as the
  // one-file mode names them).
  std::vector<std::string> planes = kDefaultBatchPlanes;
  // The config attribute of an output recording: the batch settings (method, model,
  // precision, input) and the input's own config (batch_settings_text()).
  std::string settings_text;
  polar::recording::Compression compression;
  bool overwrite = false; // start over instead of resuming
};

// "[polarctl demosaic]" key = value lines of the settings (with `confidence`, the lines of
// demosaic_confidence_text when a confidence plane is asked for), then the input's config after
// an "[input config]" line: what an output recording's config attribute holds, and what a
// resume compares (so a rerun with other settings is refused, not mixed into one file).
std::string batch_settings_text(const std::string &input, const std::string &method, const std::string &model,
                                const std::string &precision, int tile, const std::string &input_config,
                                const std::vector<std::string> &planes = kDefaultBatchPlanes,
                                const std::string &confidence = {});

// An output recording when `path` ends .h5/.hdf5, else an output directory. The error names
// the output, why it cannot be resumed (other settings, other input size, more frames than
// the input) and --overwrite.
polar::Result<std::unique_ptr<BatchSink>> open_batch_sink(const std::string &path, const BatchSource &source,
                                                          const BatchSinkOptions &options);

} // namespace polarctl

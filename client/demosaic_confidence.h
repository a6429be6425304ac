#pragma once
// polarctl demosaic's confidence planes (docs/confidence.md), shared by its one-file mode
// (--output-dir --confidence) and its batch mode (--output, validity/aolp_sigma in --planes):
// the noise-model options and the computation of one frame's planes.
#include <optional>
#include <string>

#include "core/polar_planes.h"
#include "core/status.h"
#include "demosaic/confidence_planes.h"
#include "option_parser.h"

namespace polarctl {

// The options that only a confidence plane uses.
inline constexpr const char *kConfidenceOptionNames[] = {"gain-db", "full-well", "read-noise"};

struct DemosaicConfidence {
  polar::ConfidenceSettings settings;        // --full-well, --read-noise; the thresholds' defaults
  polar::ConfidenceCalibration calibration;  // the demosaic method's (confidence_calibration)
  std::optional<double> gain_db;             // --gain-db; none: each frame's own gain
};

// Reads --gain-db, --full-well and --read-noise for `method`'s planes; nullopt with `error`
// naming the flag and its accepted range. --gain-db is kept only when given (its fallback, 0,
// is what a frame without a recorded gain gets anyway).
std::optional<DemosaicConfidence> parse_demosaic_confidence(const OptionParser &parser, const std::string &method,
                                                            std::string &error);

// Fills planes.validity and/or planes.aolp_sigma of one demosaiced frame: `mosaic` is the
// normalised mosaic the planes came from, `bits` the sensor codes' depth, `frame_gain_db` the
// frame's own analog gain (used unless confidence.gain_db is set).
polar::Status add_demosaic_confidence(const DemosaicConfidence &confidence, const polar::ImageF &mosaic, int bits,
                                      double frame_gain_db, polar::PolarPlanes &planes, bool want_validity = true,
                                      bool want_sigma = true);

// "confidence ... = ..." lines of every setting above, for the batch settings text (so that a
// resume with other confidence settings is refused).
std::string demosaic_confidence_text(const DemosaicConfidence &confidence);

} // namespace polarctl

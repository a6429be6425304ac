// polarctl demosaic's confidence planes (client/demosaic_confidence.h).
#include "demosaic_confidence.h"

#include <cstdio>

namespace polarctl {
namespace {

// Round-trippable, so that the settings text changes whenever a value does.
std::string exact(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

} // namespace

std::optional<DemosaicConfidence> parse_demosaic_confidence(const OptionParser &parser, const std::string &method,
                                                            std::string &error) {
  DemosaicConfidence confidence;
  const auto full_well = parser.real("full-well", 1.0, 1e12, error);
  const auto read_noise = parser.real("read-noise", 0.0, 1e6, error);
  if (!full_well || !read_noise)
    return std::nullopt;
  confidence.settings.sensor = {*full_well, *read_noise};
  if (parser.has("gain-db")) {
    confidence.gain_db = parser.real("gain-db", 0.0, 48.0, error);
    if (!confidence.gain_db)
      return std::nullopt;
  }
  confidence.calibration = polar::confidence_calibration(method);
  return confidence;
}

polar::Status add_demosaic_confidence(const DemosaicConfidence &confidence, const polar::ImageF &mosaic, int bits,
                                      double frame_gain_db, polar::PolarPlanes &planes, bool want_validity,
                                      bool want_sigma) {
  const polar::ConfidenceInputs in{&mosaic, confidence.gain_db.value_or(frame_gain_db), bits};
  return polar::compute_confidence(in, confidence.settings, confidence.calibration, planes, want_validity, want_sigma);
}

std::string demosaic_confidence_text(const DemosaicConfidence &c) {
  const polar::ConfidenceSettings &s = c.settings;
  return "confidence gain_db = " + (c.gain_db ? exact(*c.gain_db) : std::string("each frame's")) +
         "\nconfidence full_well = " + exact(s.sensor.full_well_electrons) +
         "\nconfidence read_noise = " + exact(s.sensor.read_noise_electrons) +
         "\nconfidence saturation = " + exact(s.saturation) + "\nconfidence s0_floor = " + exact(s.s0_floor) +
         "\nconfidence dolp_floor = " + exact(s.dolp_floor) +
         "\nconfidence unpolarised_sigmas = " + exact(s.unpolarised_sigmas) +
         "\nconfidence noise_gain = " + exact(c.calibration.noise_gain) +
         "\nconfidence structure_gain = " + exact(c.calibration.structure_gain) + "\n";
}

} // namespace polarctl

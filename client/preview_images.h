#pragma once
// Pictures a person can look at: 8-bit colour PNG previews of the polarization planes.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/polar_planes.h"
#include "core/status.h"

namespace polarctl {

// intensity.png (S0 stretched to its 99.5th percentile), aolp.png (AoLP as HSV hue,
// -90°..90° around the colour wheel), dolp.png (DoLP 0..1 through the perceptual viridis
// colormap) and composite.png (hue = AoLP, saturation = DoLP, value = intensity), as PNG
// bytes, for a caller that stages its outputs (core/staged_files.h: polarctl demosaic and
// snapshot).
using EncodedFiles = std::vector<std::pair<std::string, std::vector<std::uint8_t>>>;
polar::Result<EncodedFiles> encode_previews(const polar::PolarPlanes &planes);

} // namespace polarctl

#pragma once
// Pictures a person can look at: 8-bit colour PNG previews of the polarization planes.
#include <string>

#include "core/polar_planes.h"
#include "core/status.h"

namespace polarctl {

// Writes into `dir`: intensity.png (S0 stretched to its 99.5th percentile), aolp.png
// (AoLP as HSV hue, -90°..90° around the colour wheel), dolp.png (DoLP 0..1 through the
// perceptual viridis colormap) and composite.png (hue = AoLP, saturation = DoLP,
// value = intensity). Returns the first write error.
polar::Status write_previews(const std::string &dir, const polar::PolarPlanes &planes);

} // namespace polarctl

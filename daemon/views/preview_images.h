#pragma once
// Pictures a person can look at: 8-bit colour PNG previews of the polarization planes, in
// the colours of views/view_colours.h (the web view's JPEGs use the same mapping).
#include "core/polar_planes.h"
#include "core/status.h"
#include "views/encoded_files.h"

namespace polar::views {

// intensity.png (S0 stretched to its 99.5th percentile), aolp.png (AoLP as HSV hue,
// -90°..90° around the colour wheel), dolp.png (DoLP 0..1 through the perceptual viridis
// colormap) and composite.png (hue = AoLP, saturation = DoLP, value = intensity), as PNG
// bytes, for a caller that stages its outputs (core/staged_files.h: polarctl demosaic and
// snapshot) or zips them (views/zip_archive.h). s0, aolp and dolp must be present and of
// one size, else the error names the plane.
Result<EncodedFiles> encode_previews(const PolarPlanes &planes);

} // namespace polar::views

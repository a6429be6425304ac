#pragma once
// The pictures a person looks at, one per view of the polarization planes, with the colours
// of polarctl snapshot's PNGs (views/preview_images.h): the web view's live stream encodes
// them as JPEG, the snapshot as PNG.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/polar_planes.h"
#include "core/status.h"

namespace polar::views {

enum class View {
  Composite, // hue = AoLP, saturation = DoLP, value = intensity
  Intensity, // S0 stretched to its 99.5th percentile, grey
  Aolp,      // AoLP as HSV hue, -90°..90° around the colour wheel
  Dolp,      // DoLP 0..1 through the perceptual viridis colormap
};
inline constexpr std::array<View, 4> kAllViews = {View::Composite, View::Intensity, View::Aolp, View::Dolp};

// "composite", "intensity", "aolp", "dolp".
const char *view_name(View view);
// The inverse of view_name(); nullopt for anything else (exact, lower case).
std::optional<View> parse_view(std::string_view name);

// The view as baseline JPEG bytes (quality 1..100), the planes' size. The planes it needs
// (s0; aolp; dolp; all three for the composite) must be present and of one size, else an
// error names the missing plane.
Result<std::vector<std::uint8_t>> encode_view_jpeg(const PolarPlanes &planes, View view, int quality);

// OpenCV runs some of the colour conversions on worker threads of its own, as many as there
// are cores, at the caller's priority. A daemon that makes pictures beside a busy pipeline
// (polard's web view) calls this once, so that pictures are made on the calling thread
// alone and take no core from the demosaicer's workers. Process-wide (OpenCV's setting).
void make_pictures_on_calling_thread();

} // namespace polar::views

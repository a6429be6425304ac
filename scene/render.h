#pragma once
// Rendering a scene into ground-truth planes and an IMX250MZR mosaic in normalised units.
//
//   mosaic(x, y) = clamp(scale * I_theta + noise, 0, 1),
//   I_theta = 0.5 * S0 * (1 + DoLP * cos(2 * (AoLP - theta))),
// theta being the filter over delivered pixel (x, y) (region.phase()). Turn the result
// into camera bytes with polar::encode_mosaic (core/pixel_format.h), which quantises.
//
// Everything is a pure function of its inputs: no global state, and noise comes from a
// counter-based generator keyed by (noise seed, frame, SENSOR pixel), so it does not
// depend on the thread count, and a region of interest gets exactly the values of the
// full-sensor render at its pixels (noise included).
//
// Sensor imperfections (Exposure, default off; never in the truth planes): the filters'
// axes may be off by per-filter angles (theta + offset), and a pixel may take part of its
// neighbours' light (crosstalk c): the noise-free value v becomes
//   (1 - c) v + c * (mean of its 4 neighbours in the delivered region),
// i.e. c/4 * their sum inside the region; at the region's edges the mean is over the
// neighbours that exist, so a flat field stays flat. Both apply before noise and clamping.
// With crosstalk, a region's border pixels therefore differ from the full sensor's.
//
// Speed: render_frame() evaluates the scene once per pixel and writes the mosaic (and,
// if asked, the truth planes) straight from it, without trigonometry per pixel; use it
// on the frame path. render_mosaic() re-renders a mosaic from stored truth planes; it
// agrees with render_frame() to within 1e-6 (it has to rebuild cos/sin of 2*AoLP).
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "core/image.h"
#include "core/mosaic_phase.h"
#include "core/status.h"
#include "scene/scene.h"
#include "scene/truth.h"

namespace polar::scene {

// Gaussian approximation of shot and read noise. A full-scale pixel value corresponds to
// `full_scale_electrons` (the sensor's full well divided by the analog gain), so a
// normalised signal v has standard deviation sqrt(v * F + read^2) / F.
struct NoiseModel {
  float full_scale_electrons = 10500.0f; // IMX250MZR full well, unity gain
  float read_noise_electrons = 2.5f;
  std::uint64_t seed = 0; // with the frame index and the sensor pixel, keys the noise
};

// Sensor imperfections; the defaults are a perfect sensor.
struct SensorImperfections {
  // Degrees added to the axes of the 0, 45, 90 and 135 degree filters.
  std::array<float, 4> polariser_offsets_deg{0.0f, 0.0f, 0.0f, 0.0f};
  float crosstalk = 0.0f; // c in [0, kMaxCrosstalk)

  bool perfect() const;
  friend bool operator==(const SensorImperfections &, const SensorImperfections &) = default;
};
inline constexpr float kMaxCrosstalk = 0.5f;     // exclusive
inline constexpr float kMaxPolariserOffsetDeg = 45.0f; // |offset| <= this

// Parses "a,b,c,d" (degrees for the 0, 45, 90, 135 degree filters, each in [-45, 45]), as
// the --polariser-offsets-deg options take it. The error says what is accepted.
Result<std::array<float, 4>> parse_polariser_offsets_deg(std::string_view text);

struct Exposure {
  // Multiplies I_theta before noise and clamping (exposure time and gain relative to the
  // scene's nominal exposure, at which I_theta <= 1).
  float scale = 1.0f;
  std::optional<NoiseModel> noise = std::nullopt; // none: noiseless
  SensorImperfections imperfections{};

  // Error unless scale is finite and > 0 and the noise parameters are finite with
  // full_scale_electrons > 0 and read_noise_electrons >= 0, the polariser offsets are finite
  // within [-45, 45] degrees and the crosstalk is in [0, 0.5).
  Status validate() const;
};

// Ground truth of `region` of frame `frame`. Errors: region outside the scene's sensor.
Status render_truth(const Scene &scene, std::uint64_t frame, const SensorRegion &region, Truth &out);

// The mosaic of a frame; with `truth` non-null, also its ground truth (same as
// render_truth). Rows are split over `threads` threads (>= 1); the result does not depend
// on it. Errors: region outside the sensor, bad exposure, threads < 1.
Status render_frame(const Scene &scene, std::uint64_t frame, const SensorRegion &region, const Exposure &exposure,
                    ImageF &mosaic, Truth *truth = nullptr, int threads = 1);

// The mosaic seen through filters in `phase` by a sensor looking at `truth`. Noise is
// keyed by truth.frame and the sensor pixels of truth.region (so with
// phase == truth.region.phase() this is render_frame's mosaic). Errors: planes of
// different sizes, or sizes that are not truth.region's; bad exposure.
Status render_mosaic(const Truth &truth, MosaicPhase phase, const Exposure &exposure, ImageF &mosaic);
// Same, in the phase of truth.region.
Status render_mosaic(const Truth &truth, const Exposure &exposure, ImageF &mosaic);

} // namespace polar::scene

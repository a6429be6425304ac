#pragma once
// Per-pixel confidence of a demosaiced frame (docs/confidence.md has the definitions and
// how the sigma was calibrated): a validity bitmask, and the AoLP standard deviation that
// the sensor's noise at the frame's gain and the method's own error give.
//
// Noise model, in normalised input units (1 = full scale of one pixel): a pixel of value I
// has variance I / E + (r / E)^2 + q^2 / 12, E = full_well_electrons / gain (electrons per
// full scale at the frame's analog gain), r = read_noise_electrons, q = one code of the
// pixel format. S1 = I0 - I90 and S2 = I45 - I135 then each have variance
// var_S = S0 / E + 2 (r / E)^2 + q^2 / 6, whatever the angle. The exposure time enters
// through the signal I itself.
//
// AoLP = 0.5 atan2(S2, S1) with P = sqrt(S1^2 + S2^2) has, to first order, the standard
// deviation 0.5 sigma_P / P. The method shapes sigma_P: it averages neighbours (less
// noise: noise_gain < 1) and mistakes intensity structure for polarisation (an error that
// grows with the local S0 gradient: structure_gain), so
//     sigma_P^2 = noise_gain^2 var_S + (structure_gain |grad S0|)^2
// and sigma_AoLP = min(0.5 sigma_P / P, pi / sqrt(12)), the cap being the deviation of an
// angle spread evenly over its period (what an unpolarised pixel's AoLP is).
#include <cstdint>
#include <string_view>

#include "core/image.h"
#include "core/polar_planes.h"
#include "core/status.h"

namespace polar {

// The AoLP sigma's largest value, pi / sqrt(12): the deviation of an undefined angle.
inline constexpr double kAolpSigmaCap = 0.90689968211710892;

// Bits of the validity plane; 0 means the pixel's AoLP and DoLP can be trusted.
enum ValidityBit : std::uint8_t {
  kValiditySaturated = 1,   // a pixel of a 2x2 neighbourhood holding it (its 3x3 window) at saturation
  kValidityDark = 2,        // S0 below s0_floor
  kValidityUnpolarised = 4, // P below unpolarised_sigmas * sigma_P, or DoLP below dolp_floor: AoLP undefined
};

// The sensor's noise, at unity gain (the IMX250MZR's datasheet values by default).
struct SensorNoise {
  double full_well_electrons = 10500.0; // electrons at full scale, gain 0 dB
  double read_noise_electrons = 2.5;
};

// [confidence] in the daemon's config; `polarctl demosaic` takes the same as options.
struct ConfidenceSettings {
  SensorNoise sensor;
  double saturation = 0.995;       // fraction of full scale at or above which a pixel is saturated, [0.001, 1]
  double s0_floor = 0.01;          // S0 (in [0, 2]) below which a pixel is dark
  double dolp_floor = 0.0;         // DoLP below which AoLP is undefined, whatever the noise, [0, 0.999]
  double unpolarised_sigmas = 2.0; // P below this many sigma_P is noise, [0, 10]
};

// What a method does to sigma_P (see the top of this file). Fitted on rendered scenes with
// ground truth by bench/confidence_bench.cpp (never on the evaluation set).
struct ConfidenceCalibration {
  double noise_gain = 1.0;
  double structure_gain = 0.0;
};

// The calibration of a method by name ("superpixel", "bilinear", "bicubic", "ic", "pfadn");
// an unknown name gets each gain's largest value in the table (the widest sigma).
ConfidenceCalibration confidence_calibration(std::string_view method);

// The terms of the model above, shared by compute_confidence and the calibration bench.
struct NoiseTerms {
  float inv_electrons = 0; // 1 / E
  float variance_floor = 0; // 2 (r / E)^2 + q^2 / 6
};
// Errors: full_well_electrons not > 0, read_noise_electrons < 0, a gain that is not finite,
// bits outside [1, 16].
Result<NoiseTerms> noise_terms(const SensorNoise &sensor, double gain_db, int bits);
// var_S at a pixel of S0 `s0`.
inline float stokes_variance(const NoiseTerms &t, float s0) {
  return (s0 > 0 ? s0 : 0.0f) * t.inv_electrons + t.variance_floor;
}
// sigma_P from var_S and |grad S0|.
float polarisation_sigma(float stokes_variance, float s0_gradient, const ConfidenceCalibration &calibration);
// sigma_AoLP from sigma_P and P, capped at pi / sqrt(12).
float aolp_sigma_of(float polarisation_sigma, float p);
// |grad S0| at (x, y) by central differences (one-sided at the borders).
float s0_gradient(const ImageF &s0, int x, int y);

// What one frame's confidence needs besides the planes.
struct ConfidenceInputs {
  const ImageF *mosaic = nullptr; // the normalised mosaic the planes came from (saturation)
  double gain_db = 0.0;           // the frame's analog gain
  int bits = 12;                  // bits per pixel of the camera's format (one code = 1/(2^bits - 1) of full scale)
};

// Fills `planes.validity` (ValidityBit per pixel) and `planes.aolp_sigma` (radians) from
// `planes.s0/s1/s2/dolp` and `in.mosaic`, resizing them; either may be skipped with
// want_validity / want_sigma false (it is then left empty). Errors name a size mismatch.
Status compute_confidence(const ConfidenceInputs &in, const ConfidenceSettings &settings,
                          const ConfidenceCalibration &calibration, PolarPlanes &planes, bool want_validity = true,
                          bool want_sigma = true);

} // namespace polar

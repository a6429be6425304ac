#include "demosaic/confidence_planes.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace polar {
namespace {

struct MethodCalibration {
  std::string_view method;
  ConfidenceCalibration calibration;
};

// Fitted by `polar-confidence-bench --fit` (docs/confidence.md has the run and its
// coverage): the gains whose sigma covers the AoLP errors as a Gaussian would, on rendered
// scenes with noise, seeds that the check and the tests do not use. pfadn: the shipped
// default model. An unknown method gets each gain's largest value (the widest sigma).
constexpr MethodCalibration kCalibrations[] = {
    {"superpixel", {0.58, 0.93}}, {"bilinear", {0.77, 0.54}}, {"bicubic", {0.89, 0.58}},
    {"ic", {0.89, 0.53}},         {"pfadn", {0.42, 1.14}},
};
constexpr ConfidenceCalibration kUnknownMethod = {0.89, 1.14};

bool same_size(const ImageF &a, const ImageF &b) { return a.width() == b.width() && a.height() == b.height(); }

// Per row, whether any pixel of the 3x3 window around each pixel is at or above `level`.
void saturated_windows(const ImageF &mosaic, float level, ImageU8 &out) {
  const int w = mosaic.width(), h = mosaic.height();
  std::vector<std::uint8_t> horizontal(std::size_t(w) * std::size_t(h));
  for (int y = 0; y < h; ++y) {
    const float *row = mosaic.row(y);
    std::uint8_t *dst = horizontal.data() + std::size_t(y) * std::size_t(w);
    for (int x = 0; x < w; ++x) {
      const bool left = x > 0 && row[x - 1] >= level, right = x + 1 < w && row[x + 1] >= level;
      dst[x] = std::uint8_t(left || row[x] >= level || right);
    }
  }
  for (int y = 0; y < h; ++y) {
    const std::uint8_t *up = horizontal.data() + std::size_t(y > 0 ? y - 1 : y) * std::size_t(w);
    const std::uint8_t *mid = horizontal.data() + std::size_t(y) * std::size_t(w);
    const std::uint8_t *down = horizontal.data() + std::size_t(y + 1 < h ? y + 1 : y) * std::size_t(w);
    std::uint8_t *dst = out.row(y);
    for (int x = 0; x < w; ++x)
      dst[x] = (up[x] | mid[x] | down[x]) ? kValiditySaturated : 0;
  }
}

} // namespace

Result<NoiseTerms> noise_terms(const SensorNoise &sensor, double gain_db, int bits) {
  if (bits < 1 || bits > 16)
    return Status::error("confidence: bits per pixel " + std::to_string(bits) + " outside [1, 16]");
  if (!(sensor.full_well_electrons > 0) || !(sensor.read_noise_electrons >= 0) || !std::isfinite(gain_db))
    return Status::error("confidence: the noise model needs full_well_electrons > 0, read_noise_electrons >= 0 "
                         "and a finite gain");
  const double e = sensor.full_well_electrons / std::pow(10.0, gain_db / 20.0);
  const double read = sensor.read_noise_electrons / e;
  const double code = 1.0 / double((1u << bits) - 1u);
  return NoiseTerms{float(1.0 / e), float(2.0 * read * read + code * code / 6.0)};
}

float polarisation_sigma(float stokes_variance, float s0_gradient, const ConfidenceCalibration &c) {
  const float noise = float(c.noise_gain * c.noise_gain) * stokes_variance;
  const float structure = float(c.structure_gain) * s0_gradient;
  return std::sqrt(noise + structure * structure);
}

float aolp_sigma_of(float polarisation_sigma, float p) {
  return p > 0.0f ? std::min(0.5f * polarisation_sigma / p, float(kAolpSigmaCap)) : float(kAolpSigmaCap);
}

float s0_gradient(const ImageF &s0, int x, int y) {
  const int w = s0.width(), h = s0.height();
  const int x0 = std::max(x - 1, 0), x1 = std::min(x + 1, w - 1);
  const int y0 = std::max(y - 1, 0), y1 = std::min(y + 1, h - 1);
  const float gx = x1 > x0 ? (s0.at(x1, y) - s0.at(x0, y)) / float(x1 - x0) : 0.0f;
  const float gy = y1 > y0 ? (s0.at(x, y1) - s0.at(x, y0)) / float(y1 - y0) : 0.0f;
  return std::sqrt(gx * gx + gy * gy);
}

ConfidenceCalibration confidence_calibration(std::string_view method) {
  for (const auto &m : kCalibrations)
    if (m.method == method)
      return m.calibration;
  return kUnknownMethod;
}

Status compute_confidence(const ConfidenceInputs &in, const ConfidenceSettings &settings,
                          const ConfidenceCalibration &calibration, PolarPlanes &planes, bool want_validity,
                          bool want_sigma) {
  const int w = planes.width(), h = planes.height();
  for (const ImageF *p : {&planes.s1, &planes.s2, &planes.dolp})
    if (!same_size(*p, planes.s0))
      return Status::error("confidence: the planes differ in size");
  if (want_validity && (!in.mosaic || !same_size(*in.mosaic, planes.s0)))
    return Status::error("confidence: the mosaic is not the planes' size (" + std::to_string(w) + "x" +
                         std::to_string(h) + ")");
  const Result<NoiseTerms> terms = noise_terms(settings.sensor, in.gain_db, in.bits);
  if (!terms)
    return terms.status();
  const float k = float(settings.unpolarised_sigmas);
  const float s0_floor = float(settings.s0_floor), dolp_floor = float(settings.dolp_floor);

  if (want_validity) {
    planes.validity.resize(w, h);
    saturated_windows(*in.mosaic, float(settings.saturation), planes.validity);
  } else {
    planes.validity = ImageU8();
  }
  if (want_sigma)
    planes.aolp_sigma.resize(w, h);
  else
    planes.aolp_sigma = ImageF();

  for (int y = 0; y < h; ++y) {
    const float *s0 = planes.s0.row(y), *s1 = planes.s1.row(y), *s2 = planes.s2.row(y), *dolp = planes.dolp.row(y);
    std::uint8_t *valid = want_validity ? planes.validity.row(y) : nullptr;
    float *sigma = want_sigma ? planes.aolp_sigma.row(y) : nullptr;
    for (int x = 0; x < w; ++x) {
      const float sigma_p =
          polarisation_sigma(stokes_variance(*terms, s0[x]), s0_gradient(planes.s0, x, y), calibration);
      const float p = std::sqrt(s1[x] * s1[x] + s2[x] * s2[x]);
      if (sigma)
        sigma[x] = aolp_sigma_of(sigma_p, p);
      if (valid) {
        std::uint8_t bits = valid[x];
        if (!(s0[x] >= s0_floor))
          bits |= kValidityDark;
        if (!(p >= k * sigma_p) || !(dolp[x] >= dolp_floor))
          bits |= kValidityUnpolarised;
        valid[x] = bits;
      }
    }
  }
  return {};
}

} // namespace polar

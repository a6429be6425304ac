#pragma once
// Accuracy of a demosaiced frame against ground truth, as the paper's Table I reports it:
// S0 PSNR and MAE, AoLP mean absolute error in degrees with the 180° wrap, over pixels
// whose true DoLP is high enough for the angle to be defined.
#include "core/image.h"
#include "core/status.h"

namespace polar {

struct QualityOptions {
  int border = 0;                  // pixels ignored on every side (network/interpolation borders)
  double s0_peak = 2.0;            // full-scale S0 (PSNR of S0 at peak 2 equals PSNR of S0/2 at peak 1)
  double dolp_mask_threshold = 0.05; // AoLP is scored only where true DoLP >= this
};

struct QualityReport {
  double s0_psnr_db = 0;
  double s0_mae = 0;
  double aolp_mae_deg = 0;        // all pixels inside the border
  double aolp_mae_deg_masked = 0; // pixels with true DoLP >= threshold
  double dolp_mae = 0;
  long long pixels = 0;
  long long masked_pixels = 0;
};

// Smallest difference of two angles of period pi (AoLP), in radians, in [0, pi/2].
double aolp_difference(double a, double b);

// All images must have the same size, larger than twice the border; an error says which differs.
Result<QualityReport> measure_quality(const ImageF &s0, const ImageF &aolp, const ImageF &dolp,
                                      const ImageF &true_s0, const ImageF &true_aolp, const ImageF &true_dolp,
                                      const QualityOptions &options = {});

// How well an AoLP sigma describes the errors (docs/confidence.md): of the pixels inside the
// border, those the validity plane marks valid (0), and of these those whose true AoLP lies
// within +-1 sigma of the estimate (68.3% of them for a calibrated sigma).
struct SigmaCoverage {
  long long pixels = 0;
  long long valid = 0;
  long long within = 0;
  double valid_fraction() const { return pixels ? double(valid) / double(pixels) : 0.0; }
  double within_fraction() const { return valid ? double(within) / double(valid) : 0.0; }
  SigmaCoverage &operator+=(const SigmaCoverage &o) {
    pixels += o.pixels;
    valid += o.valid;
    within += o.within;
    return *this;
  }
};
// All planes must have the same size, larger than twice the border.
Result<SigmaCoverage> measure_sigma_coverage(const ImageF &aolp, const ImageF &aolp_sigma, const ImageU8 &validity,
                                             const ImageF &true_aolp, int border = 0);

} // namespace polar

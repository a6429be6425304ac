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

} // namespace polar

#include "core/quality_metrics.h"

#include <cmath>
#include <numbers>
#include <string>

namespace polar {

double aolp_difference(double a, double b) {
  double d = std::fmod(std::fabs(a - b), std::numbers::pi);
  return d > std::numbers::pi / 2 ? std::numbers::pi - d : d;
}

Result<QualityReport> measure_quality(const ImageF &s0, const ImageF &aolp, const ImageF &dolp,
                                      const ImageF &true_s0, const ImageF &true_aolp, const ImageF &true_dolp,
                                      const QualityOptions &options) {
  const int w = true_s0.width(), h = true_s0.height();
  const struct {
    const ImageF *image;
    const char *name;
  } all[] = {{&s0, "s0"}, {&aolp, "aolp"}, {&dolp, "dolp"}, {&true_aolp, "true aolp"}, {&true_dolp, "true dolp"}};
  for (const auto &[image, name] : all)
    if (image->width() != w || image->height() != h)
      return Status::error(std::string(name) + " is " + std::to_string(image->width()) + "x" +
                           std::to_string(image->height()) + ", ground truth is " + std::to_string(w) + "x" +
                           std::to_string(h));
  const int b = options.border;
  if (b < 0 || w <= 2 * b || h <= 2 * b)
    return Status::error("border " + std::to_string(b) + " leaves no pixels of a " + std::to_string(w) + "x" +
                         std::to_string(h) + " image");

  double se = 0, ae = 0, angle = 0, angle_masked = 0, dolp_err = 0;
  long long n = 0, n_masked = 0;
  for (int y = b; y < h - b; ++y)
    for (int x = b; x < w - b; ++x) {
      const double e = double(s0.at(x, y)) - true_s0.at(x, y);
      se += e * e;
      ae += std::fabs(e);
      const double d = aolp_difference(aolp.at(x, y), true_aolp.at(x, y));
      angle += d;
      if (true_dolp.at(x, y) >= options.dolp_mask_threshold) {
        angle_masked += d;
        ++n_masked;
      }
      dolp_err += std::fabs(double(dolp.at(x, y)) - true_dolp.at(x, y));
      ++n;
    }
  constexpr double deg = 180.0 / std::numbers::pi;
  QualityReport r;
  r.pixels = n;
  r.masked_pixels = n_masked;
  const double mse = se / double(n);
  r.s0_psnr_db = mse > 0 ? 10.0 * std::log10(options.s0_peak * options.s0_peak / mse) : INFINITY;
  r.s0_mae = ae / double(n);
  r.aolp_mae_deg = angle / double(n) * deg;
  r.aolp_mae_deg_masked = n_masked ? angle_masked / double(n_masked) * deg : 0.0;
  r.dolp_mae = dolp_err / double(n);
  return r;
}

Result<SigmaCoverage> measure_sigma_coverage(const ImageF &aolp, const ImageF &aolp_sigma, const ImageU8 &validity,
                                             const ImageF &true_aolp, int border) {
  const int w = true_aolp.width(), h = true_aolp.height();
  if (aolp.width() != w || aolp.height() != h || aolp_sigma.width() != w || aolp_sigma.height() != h ||
      validity.width() != w || validity.height() != h)
    return Status::error("sigma coverage: the AoLP, sigma, validity and true AoLP planes differ in size");
  if (border < 0 || w <= 2 * border || h <= 2 * border)
    return Status::error("sigma coverage: a border of " + std::to_string(border) + " leaves no pixel of " +
                         std::to_string(w) + "x" + std::to_string(h));
  SigmaCoverage c;
  for (int y = border; y < h - border; ++y)
    for (int x = border; x < w - border; ++x) {
      ++c.pixels;
      if (validity.at(x, y) != 0)
        continue;
      ++c.valid;
      c.within += aolp_difference(aolp.at(x, y), true_aolp.at(x, y)) <= aolp_sigma.at(x, y);
    }
  return c;
}

} // namespace polar

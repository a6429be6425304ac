#include "scene/lcd_homography.h"

#include <cmath>

namespace polar::scene {

double Homography::determinant() const {
  const auto &a = m;
  return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) + a[2] * (a[3] * a[7] - a[4] * a[6]);
}

double Homography::conditioning() const {
  double norms = 1.0;
  for (int r = 0; r < 3; ++r)
    norms *= std::sqrt(m[std::size_t(3 * r)] * m[std::size_t(3 * r)] + m[std::size_t(3 * r + 1)] * m[std::size_t(3 * r + 1)] +
                       m[std::size_t(3 * r + 2)] * m[std::size_t(3 * r + 2)]);
  return norms > 0.0 ? std::fabs(determinant()) / norms : 0.0;
}

std::optional<Homography> Homography::inverse() const {
  const double det = determinant();
  if (det == 0.0 || !std::isfinite(det))
    return std::nullopt;
  const auto &a = m;
  const double inv = 1.0 / det;
  Homography h;
  h.m = {(a[4] * a[8] - a[5] * a[7]) * inv, (a[2] * a[7] - a[1] * a[8]) * inv, (a[1] * a[5] - a[2] * a[4]) * inv,
         (a[5] * a[6] - a[3] * a[8]) * inv, (a[0] * a[8] - a[2] * a[6]) * inv, (a[2] * a[3] - a[0] * a[5]) * inv,
         (a[3] * a[7] - a[4] * a[6]) * inv, (a[1] * a[6] - a[0] * a[7]) * inv, (a[0] * a[4] - a[1] * a[3]) * inv};
  return h;
}

} // namespace polar::scene

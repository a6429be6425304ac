#include "core/stokes.h"

#include <cmath>
#include <cstddef>

#include "kernels/polar_math.h"

namespace polar {

Stokes stokes_from_polarization(float s0, float aolp, float dolp) {
  const double polarized = double(s0) * double(dolp);
  return {s0, float(polarized * std::cos(2.0 * aolp)), float(polarized * std::sin(2.0 * aolp))};
}

float intensity_through_polarizer(const Stokes &s, float theta) {
  const double t = 2.0 * double(theta);
  return float(0.5 * (double(s.s0) + double(s.s1) * std::cos(t) + double(s.s2) * std::sin(t)));
}

void compute_aolp_dolp(PolarPlanes &planes) {
  planes.aolp.resize(planes.s0.width(), planes.s0.height());
  planes.dolp.resize(planes.s0.width(), planes.s0.height());
  compute_aolp_dolp_rows(planes, 0, planes.s0.height());
}

void compute_aolp_dolp_rows(PolarPlanes &planes, int y_begin, int y_end) {
  if (y_end <= y_begin)
    return;
  // Rows are contiguous (stride == width), so a row range is one array.
  const std::size_t offset = std::size_t(y_begin) * std::size_t(planes.s0.width());
  const std::size_t n = std::size_t(y_end - y_begin) * std::size_t(planes.s0.width());
  kernels::polar_math_active().stokes_to_aolp_dolp(planes.s0.data() + offset, planes.s1.data() + offset,
                                                   planes.s2.data() + offset, planes.aolp.data() + offset,
                                                   planes.dolp.data() + offset, n);
}

} // namespace polar

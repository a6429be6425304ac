#include "core/stokes.h"

#include <cmath>

namespace polar {

Stokes stokes_from_polarization(float s0, float aolp, float dolp) {
  const double polarized = double(s0) * double(dolp);
  return {s0, float(polarized * std::cos(2.0 * aolp)), float(polarized * std::sin(2.0 * aolp))};
}

float intensity_through_polarizer(const Stokes &s, float theta) {
  const double t = 2.0 * double(theta);
  return float(0.5 * (double(s.s0) + double(s.s1) * std::cos(t) + double(s.s2) * std::sin(t)));
}

} // namespace polar

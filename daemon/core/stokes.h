#pragma once
// Linear Stokes parameters of one pixel and of whole planes.
//
// Units as core/polar_planes.h: intensities normalised to [0,1] of full scale, S0 in
// [0,2]. S0 is the least-squares estimate (I0 + I45 + I90 + I135) / 2, which equals
// I0 + I90 (and I45 + I135) for ideal data and averages the noise of all four filters.
// S1 = I0 - I90, S2 = I45 - I135; AoLP and DoLP of whole planes come from
// kernels/polar_math.h (compute_aolp_dolp), which the kernel tier computes.
#include "core/mosaic_phase.h"

namespace polar {

struct Stokes {
  float s0 = 0;
  float s1 = 0;
  float s2 = 0;
};

inline Stokes stokes_from_intensities(float i0, float i45, float i90, float i135) {
  return {0.5f * ((i0 + i90) + (i45 + i135)), i0 - i90, i45 - i135};
}

// The Stokes vector of light with intensity s0, angle aolp (radians) and degree dolp.
Stokes stokes_from_polarization(float s0, float aolp, float dolp);

// What a pixel behind a linear polarizer at `theta` (radians from the 0° axis) sees:
// I_theta = (S0 + S1 cos 2theta + S2 sin 2theta) / 2.
float intensity_through_polarizer(const Stokes &s, float theta);
inline float intensity_through_filter(const Stokes &s, FilterAngle filter) {
  return intensity_through_polarizer(s, filter_angle_radians(filter));
}

} // namespace polar

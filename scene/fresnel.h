#pragma once
// Degree of linear polarization of light leaving a dielectric surface, from the Fresnel
// equations, as a function of the zenith angle theta between the surface normal and the
// viewing direction. Written in sin^2(theta) and cos(theta) so a renderer that knows the
// normal needs only square roots, no trigonometry. Polarization directions: diffusely
// reflected light is polarized along the normal's azimuth in the image, specularly
// reflected light perpendicular to it (azimuth + 90 degrees).
#include <cmath>

namespace polar::scene {

// Refractive index of the scene's plastics/glass.
inline constexpr float kRefractiveIndex = 1.5f;

// Diffuse (subsurface-scattered, refracted out) polarization:
//   rho_d = (n - 1/n)^2 sin^2 / (2 + 2n^2 - (n + 1/n)^2 sin^2 + 4 cos sqrt(n^2 - sin^2))
// 0 at normal incidence, rising to about 0.38 at grazing for n = 1.5.
inline float diffuse_dolp(float sin2, float cos_theta, float n = kRefractiveIndex) {
  const float a = n - 1.0f / n;
  const float b = n + 1.0f / n;
  return a * a * sin2 / (2.0f + 2.0f * n * n - b * b * sin2 + 4.0f * cos_theta * std::sqrt(n * n - sin2));
}

// Specular (mirror-reflected) polarization:
//   rho_s = 2 sin^2 cos sqrt(n^2 - sin^2) / (n^2 - sin^2 - n^2 sin^2 + 2 sin^4)
// 0 at normal and grazing incidence, 1 at Brewster's angle (56.3 degrees for n = 1.5).
inline float specular_dolp(float sin2, float cos_theta, float n = kRefractiveIndex) {
  const float num = 2.0f * sin2 * cos_theta * std::sqrt(n * n - sin2);
  const float den = n * n - sin2 - n * n * sin2 + 2.0f * sin2 * sin2;
  const float rho = num / den;
  return rho < 1.0f ? rho : 1.0f; // rounding near Brewster's angle
}

} // namespace polar::scene

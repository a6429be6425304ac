#pragma once
// Reproducible frame content for tests: demosaiced planes that are physically consistent
// and raw mosaics of sensor codes, both drawn from the caller's generator (so a test that
// fills several images from one seed keeps its values); uniform random mosaics by seed.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/image.h"
#include "core/polar_planes.h"

namespace polar::test {

// S0 in [0.05, 2], AoLP in [-pi/2, pi/2), DoLP with every filter intensity
// (S0 +- |S1,S2|)/2 inside [0, 1], and S1/S2 derived from them.
inline void fill_physical_planes(PolarPlanes &p, int w, int h, std::mt19937 &rng) {
  constexpr float kHalfPi = float(std::numbers::pi / 2);
  std::uniform_real_distribution<float> s0d(0.05f, 2.0f), ad(-kHalfPi, kHalfPi), dd(0.0f, 1.0f);
  p.resize(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float s0 = s0d(rng), a = ad(rng), d = dd(rng) * std::min(1.0f, 2.0f / s0 - 1.0f);
      p.s0.at(x, y) = s0;
      p.aolp.at(x, y) = a;
      p.dolp.at(x, y) = d;
      p.s1.at(x, y) = s0 * d * std::cos(2 * a);
      p.s2.at(x, y) = s0 * d * std::sin(2 * a);
    }
}

// Uniform `bits`-bit sensor codes, normalised to [0, 1] as the camera path delivers them.
inline void fill_random_codes(ImageF &raw, int bits, std::mt19937 &rng) {
  const int full = (1 << bits) - 1;
  std::uniform_int_distribution<int> code(0, full);
  for (auto &v : raw.span())
    v = float(code(rng)) / float(full);
}

// A mosaic of independent uniform values in [0, 1] (demosaicer tests: no structure to lean on).
inline ImageF uniform_random_mosaic(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  ImageF m(width, height);
  for (auto &v : m.span())
    v = u(rng);
  return m;
}

} // namespace polar::test

#include "scene/value_noise.h"

#include <cmath>
#include <vector>

#include "scene/counter_rng.h"

namespace polar::scene {

ValueNoise::ValueNoise(std::uint64_t seed, float coarsest_cell_px, int octaves)
    : seed_(seed), coarsest_cell_px_(coarsest_cell_px), octaves_(octaves) {}

namespace {
float lattice(std::uint64_t seed, int octave, long ix, long iy) {
  const std::uint64_t cell = (std::uint64_t(std::uint32_t(iy)) << 32) | std::uint32_t(ix);
  return unit_float(hash_words(seed, std::uint64_t(octave), cell));
}
float fade(float t) { return t * t * (3.0f - 2.0f * t); } // C1 smoothstep
} // namespace

void ValueNoise::fill_row(int y, int x0, int n, float *out) const {
  for (int i = 0; i < n; ++i)
    out[i] = 0.0f;
  if (n <= 0)
    return;
  float amplitude = 1.0f;
  float total = 0.0f;
  std::vector<float> blended; // lattice values of this row, already interpolated in y
  for (int o = 0; o < octaves_; ++o) {
    const float cell = coarsest_cell_px_ / float(1 << o);
    const float inv = 1.0f / cell;
    const float fy = (float(y) + 0.5f) * inv;
    const long iy = long(std::floor(fy));
    const float ty = fade(fy - float(iy));
    const long ix0 = long(std::floor((float(x0) + 0.5f) * inv));
    const long ix1 = long(std::floor((float(x0 + n - 1) + 0.5f) * inv)) + 1;
    blended.resize(std::size_t(ix1 - ix0 + 2));
    for (long ix = ix0; ix <= ix1 + 1; ++ix) {
      const float a = lattice(seed_, o, ix, iy);
      const float b = lattice(seed_, o, ix, iy + 1);
      blended[std::size_t(ix - ix0)] = a + (b - a) * ty;
    }
    for (int i = 0; i < n; ++i) {
      const float fx = (float(x0 + i) + 0.5f) * inv;
      const float flx = std::floor(fx);
      const std::size_t k = std::size_t(long(flx) - ix0);
      const float t = fade(fx - flx);
      out[i] += amplitude * (blended[k] + (blended[k + 1] - blended[k]) * t);
    }
    total += amplitude;
    amplitude *= 0.5f;
  }
  const float norm = 1.0f / total;
  for (int i = 0; i < n; ++i)
    out[i] *= norm;
}

} // namespace polar::scene

#pragma once
// Multi-octave value noise: random values on a square lattice, smoothly interpolated,
// summed over octaves that halve the cell size and the amplitude. A cheap, seedable,
// resolution-independent texture evaluated at pixel centres.
#include <cstdint>

namespace polar::scene {

class ValueNoise {
public:
  // `coarsest_cell_px`: lattice spacing of the first octave; each further octave halves it.
  ValueNoise(std::uint64_t seed, float coarsest_cell_px, int octaves);

  // out[i] = noise at pixel centre (x0 + i + 0.5, y + 0.5), in [0, 1).
  void fill_row(int y, int x0, int n, float *out) const;

private:
  std::uint64_t seed_;
  float coarsest_cell_px_;
  int octaves_;
};

} // namespace polar::scene

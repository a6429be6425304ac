#pragma once
// The machinery behind the bilinear and bicubic methods: each of the four polarizer
// channels is interpolated on its own sparse grid (every other row and column) with a
// symmetric separable kernel, edges replicated, then Stokes is formed per pixel.
//
// On such a grid a missing value sits exactly halfway between samples, so the kernel is
// only ever evaluated at +-0.5 and +-1.5 samples (+-1, +-3 pixels): one weight per
// distance describes it. A pixel that carries the channel keeps its sample (the kernel
// is 1 at 0 and 0 at the other integers).
//
// Work is row by row: for output row y, `cur` is mosaic row y and `vert` is the vertical
// interpolation of the rows above and below (which holds, in each column, the channel
// of that column on the other row parity). The horizontal interpolation of both then
// gives all four channels at every pixel, and which is which only depends on the
// parities of x and y and the mosaic phase. No per-pixel branches: borders come from
// padding the two row buffers by replication within each channel, and the loops are
// the tiered kernels of kernels/demosaic_rows.h.
#include <vector>

#include "demosaic/demosaicer.h"
#include "kernels/demosaic_rows.h"
#include "kernels/polar_math.h"

namespace polar {

class HalfSampleDemosaicer : public Demosaicer {
public:
  Status demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) override;

protected:
  // weights.w[k] is the kernel at +-(k + 0.5) samples; they must sum to 1/2. The row
  // and Stokes kernels are those of one tier (kernels/kernel_set.h).
  HalfSampleDemosaicer(const kernels::HalfSampleWeights &weights, const kernels::DemosaicRowKernels &rows,
                       const kernels::PolarMathKernels &math)
      : weights_(weights), rows_(rows), math_(math) {}

private:
  int pad() const { return 2 * weights_.taps - 1; } // furthest neighbour, in pixels

  kernels::HalfSampleWeights weights_;
  const kernels::DemosaicRowKernels &rows_;
  const kernels::PolarMathKernels &math_;
  std::vector<float> cur_;  // mosaic row y, padded on each side
  std::vector<float> vert_; // vertical interpolation at row y, padded likewise
};

} // namespace polar

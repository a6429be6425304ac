#pragma once
// Superpixel demosaicing: Stokes of each 2x2 cell (quarter resolution), upsampled x2
// bilinearly with the cell's value at the cell's centre (half-pixel centres, the same
// sampling as cv::resize with INTER_LINEAR), edges replicated.
#include <vector>

#include "demosaic/demosaicer.h"
#include "kernels/demosaic_rows.h"
#include "kernels/polar_math.h"

namespace polar {

class SuperpixelDemosaicer final : public Demosaicer {
public:
  // The row and Stokes kernels of one tier (kernels/kernel_set.h).
  SuperpixelDemosaicer(const kernels::DemosaicRowKernels &rows, const kernels::PolarMathKernels &math)
      : rows_(rows), math_(math) {}
  std::string_view name() const override;
  Status demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) override;

private:
  const kernels::DemosaicRowKernels &rows_;
  const kernels::PolarMathKernels &math_;
  // The cell rows an output row needs (its own and one neighbour) are computed on the
  // fly into a ring of three, so no quarter-resolution frame goes through memory.
  std::vector<float> ring_;  // 3 slots x (S0, S1, S2) x cells per row
  std::vector<float> blend_; // scratch of kernels::DemosaicRowKernels::upsample_cells
};

} // namespace polar

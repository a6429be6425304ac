#pragma once
// IC demosaicing: edge-directed interpolation after Zhang, Luo, Hui and Chang, "Image
// interpolation for division of focal plane polarimeters with intensity correlation"
// (Opt. Express 24(18), 2016), the IC baseline of the PFADN paper's Table I.
//
// Two passes over the mosaic, each interpolating along the smoother of two directions:
//   1. the channel on the diagonal neighbours (on the IMX250MZR the orthogonal filter),
//      along whichever diagonal has the smaller gradient;
//   2. the channels on the horizontal and vertical neighbours, both along the smoother of
//      the row and the column: along a row, the horizontal neighbours carry one of them
//      measured and the other as estimated by pass 1 (their diagonal channel), so both
//      come from the same side of an edge.
// Gradients are sums of absolute differences of same-filter pixels two apart along the
// direction over the 3x3 neighbourhood, so a polarization pattern is not mistaken for
// an edge. Interpolation is the cubic 4-tap (-1, 9, 9, -1)/16 at +-1 and +-3 pixels
// (Keys, a = -0.5, halfway between samples). When neither direction is clearly smoother
// (gradient ratio below kDirectionRatio), pass 1 averages the two diagonals' estimates and
// pass 2 takes each channel from the direction in which it is measured. Linear and quadratic
// fields are exact away from the borders; borders mirror the mosaic about its edge
// pixels (which keeps every pixel's filter).
#include <array>
#include <vector>

#include "demosaic/demosaicer.h"
#include "kernels/polar_math.h"

namespace polar {

class IntensityCorrelationDemosaicer final : public Demosaicer {
public:
  // A direction is chosen when its gradient is this many times smaller than the other's.
  static constexpr float kDirectionRatio = 1.5f;

  // AoLP and DoLP through the Stokes kernels of one tier (kernels/kernel_set.h).
  explicit IntensityCorrelationDemosaicer(const kernels::PolarMathKernels &math) : math_(math) {}
  std::string_view name() const override;
  Status demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) override;

private:
  // The gradient along (dx, dy) summed over 3x3 neighbourhoods, one row at a time: row(y)
  // is, at x, the sum over i in -1..1 of |f(x + i + dx, y + dy) - f(x + i - dx, y - dy)|,
  // and three consecutive rows add up to the 3x3 sums. Rows are computed once, in a ring.
  class GradientRows {
  public:
    void reset(int dx, int dy);
    const float *row(const ImageF &f, int y); // valid for x in [2, f.width() - 2)

  private:
    struct Slot {
      int y = -1;
      std::vector<float> sum;
    };
    int dx_ = 0, dy_ = 0;
    std::array<Slot, 3> slots_;
    std::vector<float> diff_;
  };

  const kernels::PolarMathKernels &math_;
  ImageF padded_;   // the mosaic, mirrored kPad pixels beyond every edge
  ImageF diagonal_; // pass 1: the diagonal neighbours' channel at every padded pixel
  GradientRows gradient_a_, gradient_b_;
  std::vector<float> channels_[4]; // pass 2: one output row per filter angle
};

} // namespace polar

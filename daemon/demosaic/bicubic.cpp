#include "demosaic/bicubic.h"

namespace polar {

float keys_cubic(float d) {
  constexpr float a = -0.5f;
  const float x = d < 0 ? -d : d;
  if (x <= 1)
    return ((a + 2) * x - (a + 3)) * x * x + 1;
  if (x < 2)
    return ((a * x - 5 * a) * x + 8 * a) * x - 4 * a;
  return 0;
}

// Halfway between samples: W(0.5) = 9/16 for the two nearest, W(1.5) = -1/16 for the next.
BicubicDemosaicer::BicubicDemosaicer(const kernels::DemosaicRowKernels &rows, const kernels::PolarMathKernels &math)
    : HalfSampleDemosaicer({{keys_cubic(0.5f), keys_cubic(1.5f)}, 2}, rows, math) {}

std::string_view BicubicDemosaicer::name() const { return "bicubic"; }

} // namespace polar

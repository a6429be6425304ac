// Whole planes through a kernels/polar_math.h table.
#include "kernels/polar_math.h"

namespace polar::kernels {

void compute_aolp_dolp(const PolarMathKernels &math, PolarPlanes &planes) {
  planes.aolp.resize(planes.s0.width(), planes.s0.height());
  planes.dolp.resize(planes.s0.width(), planes.s0.height());
  compute_aolp_dolp_rows(math, planes, 0, planes.s0.height());
}

void compute_aolp_dolp_rows(const PolarMathKernels &math, PolarPlanes &planes, int y_begin, int y_end) {
  if (y_end <= y_begin)
    return;
  // Rows are contiguous (stride == width), so a row range is one array.
  const std::size_t offset = std::size_t(y_begin) * std::size_t(planes.s0.width());
  const std::size_t n = std::size_t(y_end - y_begin) * std::size_t(planes.s0.width());
  math.stokes_to_aolp_dolp(planes.s0.data() + offset, planes.s1.data() + offset, planes.s2.data() + offset,
                           planes.aolp.data() + offset, planes.dolp.data() + offset, n);
}

} // namespace polar::kernels

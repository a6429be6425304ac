#include "demosaic/bilinear.h"

namespace polar {

// Halfway between two samples the linear kernel weighs each by 1/2.
BilinearDemosaicer::BilinearDemosaicer(const kernels::DemosaicRowKernels &rows, const kernels::PolarMathKernels &math)
    : HalfSampleDemosaicer({{0.5f, 0.0f}, 1}, rows, math) {}

std::string_view BilinearDemosaicer::name() const { return "bilinear"; }

} // namespace polar

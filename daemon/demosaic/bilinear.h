#pragma once
// Bilinear demosaicing (Ratliff et al. 2009, Gao & Gruev 2011): each polarizer channel
// interpolated bilinearly on its own sparse grid at the true sub-pixel positions.
#include "demosaic/half_sample_demosaicer.h"

namespace polar {

class BilinearDemosaicer final : public HalfSampleDemosaicer {
public:
  BilinearDemosaicer(const kernels::DemosaicRowKernels &rows, const kernels::PolarMathKernels &math);
  std::string_view name() const override;
};

} // namespace polar

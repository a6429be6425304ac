#pragma once
// Bicubic demosaicing: each polarizer channel interpolated on its own sparse grid with
// the Keys cubic convolution kernel (a = -0.5), separably, edges replicated.
#include "demosaic/half_sample_demosaicer.h"

namespace polar {

// Keys' cubic convolution kernel W(d), d in samples, with a = -0.5 (the choice that makes
// it third-order accurate; OpenCV's INTER_CUBIC uses a = -0.75 instead).
float keys_cubic(float d);

class BicubicDemosaicer final : public HalfSampleDemosaicer {
public:
  BicubicDemosaicer(const kernels::DemosaicRowKernels &rows, const kernels::PolarMathKernels &math);
  std::string_view name() const override;
};

} // namespace polar

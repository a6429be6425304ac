// The avx2 tier of kernels/pfadn_layers.h: the shared kernels over 8-float AVX2+FMA
// vectors. 16 registers, so pixel blocks are smaller than AVX-512's.
#include <algorithm>
#include <cstddef>
#include <type_traits>

#include "kernels/pfadn_layers.h"
#include "kernels/reference/pfadn_layers.h"

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>

namespace polar::kernels::avx2 {
namespace {

#include "kernels/pfadn_ymm_ops.inc"

struct S8 : YmmOps {
  // Accumulators + weights + one broadcast stay within 16 ymm registers.
  static constexpr int kConvPixels1 = 12, kConvPixels2 = 6;
  static constexpr int kMosaicPixels1 = 8, kMosaicPixels2 = 4;
  static constexpr int kNarrowPixels = 4;
  // Planar blocks: 12 or 8 channels x 1 pixel vector, 4 x 2 (+ inputs + a broadcast).
  static constexpr int kPlanarVectors12 = 1, kPlanarVectors8 = 1, kPlanarVectors4 = 2;
};
using SW = S8;
using SN = S8;

} // namespace
#include "kernels/pfadn_layers_simd.inc"
} // namespace polar::kernels::avx2
#endif

namespace polar::kernels {

const PfadnLayerKernels *pfadn_layers_avx2() {
#if defined(__AVX2__) && defined(__FMA__)
  static constexpr PfadnLayerKernels table{"avx2",
                                           &avx2::conv2d,
                                           &avx2::mosaic_conv,
                                           &avx2::transposed_conv,
                                           &avx2::upsample_bilinear,
                                           &avx2::conv2d_planar,
                                           &avx2::conv2d_hwc_to_planar,
                                           &avx2::conv2d_planar_to_hwc};
  return &table;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}

} // namespace polar::kernels

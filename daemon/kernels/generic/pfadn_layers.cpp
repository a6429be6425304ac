// The generic tier of kernels/pfadn_layers.h: the shared kernels over GCC vector
// extensions of 4 floats, which the compiler maps onto the build's baseline ISA (SSE2 on
// x86-64; scalar code elsewhere), so it runs on every CPU.
#include <algorithm>
#include <cstddef>
#include <type_traits>

#include "kernels/pfadn_layers.h"
#include "kernels/reference/pfadn_layers.h"

namespace polar::kernels::generic {
namespace {

struct S4 {
  static constexpr int W = 4;
  // 16 xmm registers: accumulators + weights + one broadcast.
  static constexpr int kConvPixels1 = 12, kConvPixels2 = 6;
  static constexpr int kMosaicPixels1 = 8, kMosaicPixels2 = 4;
  static constexpr int kNarrowPixels = 4;
  // Planar blocks: 12 or 8 channels x 1 pixel vector, 4 x 2 (+ inputs + a broadcast).
  static constexpr int kPlanarVectors12 = 1, kPlanarVectors8 = 1, kPlanarVectors4 = 2;
  typedef float V __attribute__((vector_size(16)));
  typedef int Mask __attribute__((vector_size(16)));

  static Mask mask_first(int n) {
    const Mask lanes = {0, 1, 2, 3};
    return lanes < n;
  }
  static V zero() { return V{}; }
  static V set1(float v) { return V{v, v, v, v}; }
  static V load(const float *p) {
    V v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
  }
  static V load(const float *p, Mask m) {
    V v{};
    for (int i = 0; i < W; ++i)
      if (m[i])
        v[i] = p[i];
    return v;
  }
  static void store(float *p, V v) { __builtin_memcpy(p, &v, sizeof v); }
  static void store(float *p, V v, Mask m) {
    for (int i = 0; i < W; ++i)
      if (m[i])
        p[i] = v[i];
  }
  static V fma(V a, V b, V c) { return a * b + c; }
  static V add(V a, V b) { return a + b; }
  static V sub(V a, V b) { return a - b; }
  static V max0(V a) { return a > V{} ? a : V{}; }
  static float hsum(V a) { return (a[0] + a[1]) + (a[2] + a[3]); }
};
using SW = S4;
using SN = S4;

} // namespace
#include "kernels/pfadn_layers_simd.inc"
} // namespace polar::kernels::generic

namespace polar::kernels {

const PfadnLayerKernels *pfadn_layers_generic() {
  static constexpr PfadnLayerKernels table{"generic",
                                           &generic::conv2d,
                                           &generic::mosaic_conv,
                                           &generic::transposed_conv,
                                           &generic::upsample_bilinear,
                                           &generic::conv2d_planar,
                                           &generic::conv2d_hwc_to_planar,
                                           &generic::conv2d_planar_to_hwc};
  return &table;
}

} // namespace polar::kernels

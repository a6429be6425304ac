// The avx2 tier of kernels/pfadn_layers.h: the shared kernels over 8-float AVX2+FMA
// vectors. 16 registers, so pixel blocks are smaller than AVX-512's.
#include <algorithm>
#include <cstddef>

#include "demosaic/pfadn/reference_engine.h"
#include "kernels/pfadn_layers.h"

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>

namespace polar::kernels::avx2 {
namespace {

struct S8 {
  static constexpr int W = 8;
  // Accumulators + weights + one broadcast stay within 16 ymm registers.
  static constexpr int kConvPixels1 = 12, kConvPixels2 = 6;
  static constexpr int kMosaicPixels1 = 8, kMosaicPixels2 = 4;
  static constexpr int kNarrowPixels = 4;
  using V = __m256;
  using Mask = __m256i;

  static Mask mask_first(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static V zero() { return _mm256_setzero_ps(); }
  static V set1(float v) { return _mm256_set1_ps(v); }
  static V load(const float *p) { return _mm256_loadu_ps(p); }
  static V load(const float *p, Mask m) { return _mm256_maskload_ps(p, m); }
  static void store(float *p, V v) { _mm256_storeu_ps(p, v); }
  static void store(float *p, V v, Mask m) { _mm256_maskstore_ps(p, m, v); }
  static V fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
  static V add(V a, V b) { return _mm256_add_ps(a, b); }
  static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V max0(V a) { return _mm256_max_ps(a, _mm256_setzero_ps()); }
  static float hsum(V a) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(a), _mm256_extractf128_ps(a, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
};
using SW = S8;
using SN = S8;

} // namespace
#include "kernels/pfadn_layers_simd.inc"
} // namespace polar::kernels::avx2
#endif

namespace polar::kernels {

const pfadn::Kernels *pfadn_layers_avx2() {
#if defined(__AVX2__) && defined(__FMA__)
  static constexpr pfadn::Kernels table{"avx2", &avx2::conv2d, &avx2::mosaic_conv, &avx2::transposed_conv,
                                        &avx2::upsample_bilinear};
  return &table;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}

} // namespace polar::kernels

// The avx512 tier of kernels/pfadn_layers.h: the shared kernels over 16-float AVX-512
// vectors, and 8-float ones (AVX-512VL: 32 ymm registers) for layers with 8 channels.
#include <algorithm>
#include <cstddef>
#include <type_traits>

#include "kernels/pfadn_layers.h"
#include "kernels/reference/pfadn_layers.h"

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__FMA__)
#include <immintrin.h>

namespace polar::kernels::avx512 {
namespace {

struct S16 {
  static constexpr int W = 16;
  // Accumulators + weights + one broadcast stay within 32 zmm registers.
  static constexpr int kConvPixels1 = 16, kConvPixels2 = 10;
  static constexpr int kMosaicPixels1 = 14, kMosaicPixels2 = 8;
  static constexpr int kPairedPixelPairs = 6; // the u,v heads: 12 accumulators
  // Planar blocks (pfadn_layers_simd.inc): output channels x pixel vectors = 24, 24, 16
  // accumulators beside the input vectors; the weights are broadcast memory operands.
  static constexpr int kPlanarVectors12 = 2, kPlanarVectors8 = 3, kPlanarVectors4 = 4;
  using V = __m512;
  using Mask = __mmask16;

  static Mask mask_first(int n) { return n >= 16 ? Mask(0xffff) : Mask((1u << n) - 1u); }
  static V zero() { return _mm512_setzero_ps(); }
  static V set1(float v) { return _mm512_set1_ps(v); }
  static V load(const float *p) { return _mm512_loadu_ps(p); }
  static V load(const float *p, Mask m) { return _mm512_maskz_loadu_ps(m, p); }
  // v with the lanes of m loaded from p (the others kept); lanes [begin, begin + n).
  static V load_merge(V v, const float *p, Mask m) { return _mm512_mask_loadu_ps(v, m, p); }
  static Mask mask_range(int begin, int n) { return Mask(mask_first(n) << begin); }
  static void store(float *p, V v) { _mm512_storeu_ps(p, v); }
  static void store(float *p, V v, Mask m) { _mm512_mask_storeu_ps(p, m, v); }
  static V fma(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
  static V add(V a, V b) { return _mm512_add_ps(a, b); }
  static V sub(V a, V b) { return _mm512_sub_ps(a, b); }
  // GCC 12's _mm512_max_ps and _mm512_reduce_add_ps pass an _mm512_undefined_ps() that
  // -Wuninitialized flags (GCC bug 105593); the masked forms with a defined source don't.
  static V max0(V a) { return _mm512_mask_max_ps(_mm512_setzero_ps(), Mask(0xffff), a, _mm512_setzero_ps()); }
  // Lanes [8 h, 8 h + 8) as an 8-float vector.
  static __m256 half(V a, int h) {
    return h ? _mm512_mask_extractf32x8_ps(_mm256_setzero_ps(), 0xff, a, 1)
             : _mm512_mask_extractf32x8_ps(_mm256_setzero_ps(), 0xff, a, 0);
  }
  // In place: afterwards lane p of r[c] is what lane c of r[p] was (16 x 16 floats). The
  // masked forms again, for GCC bug 105593 (see max0).
  static void transpose(V (&r)[16]) {
    V t[16];
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) {
      t[2 * i] = _mm512_maskz_unpacklo_ps(0xffff, r[2 * i], r[2 * i + 1]);
      t[2 * i + 1] = _mm512_maskz_unpackhi_ps(0xffff, r[2 * i], r[2 * i + 1]);
    }
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) {
      const __m512d a = _mm512_castps_pd(t[4 * i]), b = _mm512_castps_pd(t[4 * i + 1]);
      const __m512d c = _mm512_castps_pd(t[4 * i + 2]), d = _mm512_castps_pd(t[4 * i + 3]);
      r[4 * i] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(0xff, a, c));
      r[4 * i + 1] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(0xff, a, c));
      r[4 * i + 2] = _mm512_castpd_ps(_mm512_maskz_unpacklo_pd(0xff, b, d));
      r[4 * i + 3] = _mm512_castpd_ps(_mm512_maskz_unpackhi_pd(0xff, b, d));
    }
    // r[4 i + j] now holds rows 4i..4i+3, column j of each 4-lane group; gather the
    // 128-bit groups: output row c = 4 q + j takes group q of rows 0..15.
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      const V a = _mm512_maskz_shuffle_f32x4(0xffff, r[j], r[4 + j], 0x88);
      const V b = _mm512_maskz_shuffle_f32x4(0xffff, r[j], r[4 + j], 0xdd);
      const V e = _mm512_maskz_shuffle_f32x4(0xffff, r[8 + j], r[12 + j], 0x88);
      const V f = _mm512_maskz_shuffle_f32x4(0xffff, r[8 + j], r[12 + j], 0xdd);
      t[j] = _mm512_maskz_shuffle_f32x4(0xffff, a, e, 0x88);
      t[8 + j] = _mm512_maskz_shuffle_f32x4(0xffff, a, e, 0xdd);
      t[4 + j] = _mm512_maskz_shuffle_f32x4(0xffff, b, f, 0x88);
      t[12 + j] = _mm512_maskz_shuffle_f32x4(0xffff, b, f, 0xdd);
    }
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i)
      r[i] = t[i];
  }
  static float hsum(V a) {
    const __m256 high = _mm512_mask_extractf32x8_ps(_mm256_setzero_ps(), 0xff, a, 1);
    const __m256 low = _mm512_mask_extractf32x8_ps(_mm256_setzero_ps(), 0xff, a, 0);
    const __m256 s8 = _mm256_add_ps(low, high);
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(s8), _mm256_extractf128_ps(s8, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
};

#include "kernels/pfadn_ymm_ops.inc"

struct S8 : YmmOps {
  // AVX-512VL gives ymm code 32 registers too.
  static constexpr int kConvPixels1 = 16, kConvPixels2 = 10;
  static constexpr int kMosaicPixels1 = 14, kMosaicPixels2 = 8;
  static constexpr int kNarrowPixels = 6;
};
using SW = S16;
using SN = S8;

} // namespace
#include "kernels/pfadn_layers_simd.inc"
} // namespace polar::kernels::avx512
#endif

namespace polar::kernels {

const PfadnLayerKernels *pfadn_layers_avx512() {
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__FMA__)
  static constexpr PfadnLayerKernels table{"avx512",
                                           &avx512::conv2d,
                                           &avx512::mosaic_conv,
                                           &avx512::transposed_conv,
                                           &avx512::upsample_bilinear,
                                           &avx512::conv2d_planar,
                                           &avx512::conv2d_hwc_to_planar,
                                           &avx512::conv2d_planar_to_hwc};
  return &table;
#else
  return nullptr; // this compiler/target did not build the tier
#endif
}

} // namespace polar::kernels

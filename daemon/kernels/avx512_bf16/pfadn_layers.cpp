// The AVX512_BF16 conv2d and mosaic_conv of kernels/pfadn_layers_bf16.h (compiled with
// -mavx512bf16 on top of the avx512 tier's flags).
//
// How the work maps onto registers: as the fp32 kernels of kernels/pfadn_layers_simd.inc
// (output channels across the lanes, P pixels x NVC vectors of accumulators), but each
// step takes a PAIR of adjacent input channels: the weights of (ci, ci+1) are packed per
// call as one bf16 pair per output-channel lane, the input pair is one 32-bit broadcast,
// and vdpbf16ps adds both products to the fp32 accumulator — half the instructions of
// the fp32 FMA loop. The input window is converted to bf16 pairs once per call, row by
// row into a ring of kh rows on the stack (column chunks bound the ring: any width the
// engine hands out fits); padding lanes of the fp32 input are never read (an odd channel
// count pairs its last channel with a zero).
// Everything has internal linkage (see kernels/pfadn_layers_simd.inc for why).
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "kernels/pfadn_layers.h"
#include "kernels/pfadn_layers_bf16.h"

#if defined(__AVX512BF16__) && defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) &&         \
    defined(__FMA__)
#include <immintrin.h>

namespace polar::kernels::avx512_bf16 {
namespace {

// The input ring on the stack: 64 KiB of bf16 pairs.
constexpr int kInputWords = 16384;

// 16 output channels per vector.
struct Z16 {
  static constexpr int W = 16;
  // Accumulators + weight vectors stay within 32 zmm registers (the pairs are embedded
  // broadcasts).
  static constexpr int kConvPixels1 = 16, kConvPixels2 = 10;
  static constexpr int kMosaicPixels1 = 14, kMosaicPixels2 = 8;
  using V = __m512;
  using B = __m512i; // 16 bf16 pairs (integer-typed: no vector casts around the asm)
  static V load_bias(const float *p) { return _mm512_loadu_ps(p); }
  static B load_pairs(const std::uint32_t *p) { return _mm512_loadu_si512(p); }
  // The pair as an embedded broadcast memory operand: GCC 12 does not fold the
  // _mm512_set1_epi32 into vdpbf16ps, and the separate vpbroadcastd costs a vector
  // pipe slot per vdpbf16ps, which ate the whole gain over the fp32 FMA (measured).
  static V dp(V acc, B w, const std::uint32_t *pair) {
    asm("vdpbf16ps %2%{1to16%}, %1, %0" : "+v"(acc) : "v"(w), "m"(*pair));
    return acc;
  }
  static void store(float *p, V v, bool relu, int count) {
    // The masked max: GCC 12's _mm512_max_ps trips -Wuninitialized (GCC bug 105593).
    if (relu)
      v = _mm512_mask_max_ps(_mm512_setzero_ps(), __mmask16(0xffff), v, _mm512_setzero_ps());
    if (count >= W)
      _mm512_storeu_ps(p, v);
    else if (count > 0)
      _mm512_mask_storeu_ps(p, __mmask16((1u << count) - 1u), v);
  }
};

// 8 output channels per vector (AVX-512VL: 32 ymm registers too).
struct Y8 {
  static constexpr int W = 8;
  static constexpr int kConvPixels1 = 16, kConvPixels2 = 10;
  static constexpr int kMosaicPixels1 = 14, kMosaicPixels2 = 8;
  using V = __m256;
  using B = __m256i;
  static V load_bias(const float *p) { return _mm256_loadu_ps(p); }
  static B load_pairs(const std::uint32_t *p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i *>(p)); }
  static V dp(V acc, B w, const std::uint32_t *pair) {
    asm("vdpbf16ps %2%{1to8%}, %1, %0" : "+v"(acc) : "v"(w), "m"(*pair));
    return acc;
  }
  static void store(float *p, V v, bool relu, int count) {
    if (relu)
      v = _mm256_max_ps(v, _mm256_setzero_ps());
    if (count >= W)
      _mm256_storeu_ps(p, v);
    else if (count > 0)
      _mm256_mask_storeu_ps(p, __mmask8((1u << count) - 1u), v);
  }
};

const PfadnLayerKernels &fp32() { return *pfadn_layers_avx512(); }

int pairs_of(int cin) { return (cin + 1) / 2; }

// `cols` pixels of input row y from column x0 as bf16 pairs, `pairs` words per pixel.
void convert_row(const ConstTensorView &in, int x0, int y, int cols, int cin, std::uint32_t *dst) {
  const int pairs = pairs_of(cin);
  for (int x = 0; x < cols; ++x, dst += pairs) {
    const float *src = in.at(x0 + x, y);
    for (int c = 0; c < cin; c += 16) {
      const int n = std::min(16, cin - c);
      // Masked: the padding lanes past cin (NaN is allowed there) read as 0.
      const __m512 v = _mm512_maskz_loadu_ps(__mmask16(n >= 16 ? 0xffffu : (1u << n) - 1u), src + c);
      const __m256i b = (__m256i)_mm512_cvtneps_pbh(v);
      const int words = (n + 1) / 2;
      _mm256_mask_storeu_epi32(dst + c / 2, __mmask8(words >= 8 ? 0xffu : (1u << words) - 1u), b);
    }
  }
}

// The weights of `w` as bf16 pairs: dst[(tap * pairs + j) * co_stride + co] holds
// (w[tap][2j][co], w[tap][2j+1][co]) in its low and high halves (0 past cin).
void pack_weights(const ConvWeights &w, std::uint32_t *dst) {
  const int pairs = pairs_of(w.cin);
  for (int tap = 0; tap < w.kh * w.kw; ++tap)
    for (int j = 0; j < pairs; ++j)
      for (int co = 0; co < w.co_stride; ++co, ++dst) {
        const int ci = 2 * j;
        const float lo = w.kernel[std::ptrdiff_t(tap * w.cin + ci) * w.co_stride + co];
        const float hi = ci + 1 < w.cin ? w.kernel[std::ptrdiff_t(tap * w.cin + ci + 1) * w.co_stride + co] : 0.0f;
        *dst = std::uint32_t(bf16_bits(lo)) | std::uint32_t(bf16_bits(hi)) << 16;
      }
}

// Output columns per chunk so that `ring_rows` input rows of (chunk + extra) pixels fit.
int chunk_columns(int width, int ring_rows, int extra, int pairs, int multiple) {
  int most = kInputWords / (ring_rows * pairs) - extra;
  most = std::max(multiple, most / multiple * multiple);
  const int chunks = (width + most - 1) / most;
  int chunk = (width + chunks - 1) / chunks;
  chunk = (chunk + multiple - 1) / multiple * multiple;
  return std::min(chunk, most);
}

// Runs `wide(x)` over `width` pixels in P-pixel blocks, the last one shifted back to end
// at the row's end (it recomputes a few pixels bit for bit); `one(x)` only when the row
// is narrower than a block.
template <int P, class Wide, class One>
inline void cover_row(int width, Wide &&wide, One &&one) {
  if (width < P) {
    for (int x = 0; x < width; ++x)
      one(x);
    return;
  }
  int x = 0;
  for (; x + P <= width; x += P)
    wide(x);
  if (x < width)
    wide(width - P);
}

// ---- conv2d ----------------------------------------------------------------------------

struct ConvJob {
  const std::uint32_t *weights; // pack_weights()
  const float *bias;
  int kh, kw, pairs, co_stride;
  bool relu;
  int out_pixel_stride;
};

// P output pixels from chunk column xl of one row (rows[ky]: the ring row of input row
// y + ky, chunk column 0), output-channel vectors [cv0, cv0 + NVC).
// PAIRS: the pairs per input pixel as a constant (0: c.pairs at run time), so that the
// broadcasts' addresses are constant displacements from one pointer.
template <class S, int NVC, int P, int PAIRS>
inline void conv_block(const ConvJob &c, const std::uint32_t *const *rows, int xl, float *out, int cv0,
                       int store_count) {
  using V = typename S::V;
  using B = typename S::B;
  const int pairs = PAIRS ? PAIRS : c.pairs;
  V acc[P][NVC];
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const V b = S::load_bias(c.bias + (cv0 + j) * S::W);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[p][j] = b;
  }
  for (int ky = 0; ky < c.kh; ++ky)
    for (int kx = 0; kx < c.kw; ++kx) {
      const std::uint32_t *in = rows[ky] + std::ptrdiff_t(xl + kx) * pairs;
      const std::uint32_t *k = c.weights + std::ptrdiff_t(ky * c.kw + kx) * pairs * c.co_stride + cv0 * S::W;
      // Not unrolled: one pointer steps through the pairs, the pixels are displacements.
#pragma GCC unroll 1
      for (int j2 = 0; j2 < pairs; ++j2, k += c.co_stride) {
        const std::uint32_t *ip = in + j2;
        B wv[NVC];
#pragma GCC unroll 8
        for (int j = 0; j < NVC; ++j)
          wv[j] = S::load_pairs(k + j * S::W);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p)
#pragma GCC unroll 8
          for (int j = 0; j < NVC; ++j)
            acc[p][j] = S::dp(acc[p][j], wv[j], ip + p * pairs);
      }
    }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
#pragma GCC unroll 8
    for (int j = 0; j < NVC; ++j)
      S::store(out + std::ptrdiff_t(p) * c.out_pixel_stride + (cv0 + j) * S::W, acc[p][j], c.relu,
               store_count - j * S::W);
}

// One output row of a chunk (`cols` pixels from output column x0) for every channel vector.
template <class S, int PAIRS>
void conv_row(const ConvJob &c, const std::uint32_t *const *rows, float *out_row, int cols) {
  const int vectors = c.co_stride / S::W;
  int cv = 0;
  // Channels stored: the real ones plus the zero padding up to the pixel stride (padded
  // weights and bias are zero, so those lanes compute to exactly 0).
  for (; cv + 2 <= vectors; cv += 2) {
    const int store_count = c.out_pixel_stride - cv * S::W;
    cover_row<S::kConvPixels2>(
        cols,
        [&](int x) { conv_block<S, 2, S::kConvPixels2, PAIRS>(c, rows, x, out_row + x * c.out_pixel_stride, cv, store_count); },
        [&](int x) { conv_block<S, 2, 1, PAIRS>(c, rows, x, out_row + x * c.out_pixel_stride, cv, store_count); });
  }
  if (cv < vectors) {
    const int store_count = c.out_pixel_stride - cv * S::W;
    cover_row<S::kConvPixels1>(
        cols,
        [&](int x) { conv_block<S, 1, S::kConvPixels1, PAIRS>(c, rows, x, out_row + x * c.out_pixel_stride, cv, store_count); },
        [&](int x) { conv_block<S, 1, 1, PAIRS>(c, rows, x, out_row + x * c.out_pixel_stride, cv, store_count); });
  }
}

void conv2d(const Conv2dArgs &a) {
  if (!bf16_conv2d_covers(a)) {
    fp32().conv2d(a);
    return;
  }
  const ConvWeights &w = *a.weights;
  alignas(64) std::uint32_t weights[kBf16MaxWeightWords];
  pack_weights(w, weights);
  ConvJob c{weights, w.bias, w.kh, w.kw, pairs_of(w.cin), w.co_stride, a.relu, a.out.pixel_stride};

  alignas(64) std::uint32_t ring[kInputWords];
  const int chunk = chunk_columns(a.out.width, w.kh, w.kw - 1, c.pairs, 1);
  const std::uint32_t *rows[7];
  for (int x0 = 0; x0 < a.out.width; x0 += chunk) {
    const int cols = std::min(chunk, a.out.width - x0);
    const int in_cols = cols + w.kw - 1;
    const std::ptrdiff_t row_words = std::ptrdiff_t(in_cols) * c.pairs;
    auto slot = [&](int y) { return ring + (y % w.kh) * row_words; };
    for (int y = 0; y + 1 < w.kh; ++y)
      convert_row(a.in, x0, y, in_cols, w.cin, slot(y));
    for (int y = 0; y < a.out.height; ++y) {
      convert_row(a.in, x0, y + w.kh - 1, in_cols, w.cin, slot(y + w.kh - 1));
      for (int ky = 0; ky < w.kh; ++ky)
        rows[ky] = slot(y + ky);
      float *out_row = a.out.at(x0, y);
      // The network's wide inputs (64 channels: 32 pairs) with a constant stride.
      if (w.co_stride % Z16::W == 0)
        c.pairs == 32 ? conv_row<Z16, 32>(c, rows, out_row, cols) : conv_row<Z16, 0>(c, rows, out_row, cols);
      else
        c.pairs == 32 ? conv_row<Y8, 32>(c, rows, out_row, cols) : conv_row<Y8, 0>(c, rows, out_row, cols);
    }
  }
}

// ---- mosaic_conv -----------------------------------------------------------------------

struct MosaicJob {
  const std::uint32_t *weights[4]; // pack_weights() of each parity
  const float *bias[4];
  int pairs, co_stride, cout;
};

// P pixels (P even, or 1) from even chunk column xl of output row y (global column
// xg = chunk start + xl, also even): pixel p has column parity p & 1.
template <class S, int NVC, int P, int PAIRS>
inline void mosaic_block(const MosaicConvArgs &a, const MosaicJob &m, const std::uint32_t *const *rows, int xl,
                         int xg, int y, int cv0) {
  using V = typename S::V;
  using B = typename S::B;
  const int pairs = PAIRS ? PAIRS : m.pairs;
  const int pr = 2 * (y & 1);
  const std::uint32_t *ke = m.weights[pr] + cv0 * S::W, *ko = m.weights[pr + 1] + cv0 * S::W;
  V acc[P][NVC];
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const V be = S::load_bias(m.bias[pr] + (cv0 + j) * S::W);
    const V bo = S::load_bias(m.bias[pr + 1] + (cv0 + j) * S::W);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[p][j] = p & 1 ? bo : be;
  }
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const std::uint32_t *in = rows[dy] + std::ptrdiff_t(xl + dx) * pairs;
      const std::ptrdiff_t tap = std::ptrdiff_t(dy * 2 + dx) * pairs * m.co_stride;
#pragma GCC unroll 1
      for (int j2 = 0; j2 < pairs; ++j2) {
        const std::uint32_t *ip = in + j2;
        B we[NVC], wo[NVC];
#pragma GCC unroll 8
        for (int j = 0; j < NVC; ++j) {
          we[j] = S::load_pairs(ke + tap + std::ptrdiff_t(j2) * m.co_stride + j * S::W);
          wo[j] = S::load_pairs(ko + tap + std::ptrdiff_t(j2) * m.co_stride + j * S::W);
        }
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p)
#pragma GCC unroll 8
          for (int j = 0; j < NVC; ++j)
            acc[p][j] = S::dp(acc[p][j], p & 1 ? wo[j] : we[j], ip + p * pairs);
      }
    }
  const std::ptrdiff_t row = std::ptrdiff_t(y >> 1) * a.out_cell_row_stride;
  const int store_count = m.cout - cv0 * S::W;
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) {
    const int x = xg + p;
    float *out = a.out_parity[pr + (x & 1)] + row + std::ptrdiff_t(x >> 1) * a.out_cell_pixel_stride;
#pragma GCC unroll 8
    for (int j = 0; j < NVC; ++j)
      S::store(out + (cv0 + j) * S::W, acc[p][j], true, store_count - j * S::W);
  }
}

// `cols` output pixels of row y from even column x0 (chunk column 0), every channel vector.
template <class S, int NVC, int PAIRS>
void mosaic_span(const MosaicConvArgs &a, const MosaicJob &m, const std::uint32_t *const *rows, int x0, int cols,
                 int y, int cv) {
  constexpr int P = NVC == 1 ? S::kMosaicPixels1 : S::kMosaicPixels2;
  static_assert(P % 2 == 0, "pixel blocks start on even columns");
  if (cols < P) {
    int x = 0;
    for (; x + 2 <= cols; x += 2)
      mosaic_block<S, NVC, 2, PAIRS>(a, m, rows, x, x0 + x, y, cv);
    if (x < cols)
      mosaic_block<S, NVC, 1, PAIRS>(a, m, rows, x, x0 + x, y, cv);
    return;
  }
  int x = 0;
  for (; x + P <= cols; x += P)
    mosaic_block<S, NVC, P, PAIRS>(a, m, rows, x, x0 + x, y, cv);
  if (x < cols) {
    // Blocks start on even columns (parity): the shifted last block may end one short of
    // an odd width, whose last pixel is on an even column.
    const int last = (cols - P) & ~1;
    mosaic_block<S, NVC, P, PAIRS>(a, m, rows, last, x0 + last, y, cv);
    if (last + P < cols)
      mosaic_block<S, NVC, 1, PAIRS>(a, m, rows, cols - 1, x0 + cols - 1, y, cv);
  }
}

template <class S, int PAIRS>
void mosaic_row(const MosaicConvArgs &a, const MosaicJob &m, const std::uint32_t *const *rows, int x0, int cols,
                int y) {
  const int vectors = (m.cout + S::W - 1) / S::W;
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    mosaic_span<S, 2, PAIRS>(a, m, rows, x0, cols, y, cv);
  if (cv < vectors)
    mosaic_span<S, 1, PAIRS>(a, m, rows, x0, cols, y, cv);
}

void mosaic_conv(const MosaicConvArgs &a) {
  if (!bf16_mosaic_conv_covers(a)) {
    fp32().mosaic_conv(a);
    return;
  }
  const ConvWeights &w0 = *a.weights[0];
  const int pairs = pairs_of(w0.cin);
  const std::ptrdiff_t per_parity = std::ptrdiff_t(4) * pairs * w0.co_stride;
  alignas(64) std::uint32_t weights[kBf16MaxWeightWords];
  MosaicJob m{};
  for (int p = 0; p < 4; ++p) {
    pack_weights(*a.weights[p], weights + p * per_parity);
    m.weights[p] = weights + p * per_parity;
    m.bias[p] = a.weights[p]->bias;
  }
  m.pairs = pairs;
  m.co_stride = w0.co_stride;
  m.cout = w0.cout;

  alignas(64) std::uint32_t ring[kInputWords];
  const int chunk = chunk_columns(a.width, 2, 1, pairs, 2); // even: chunks start on even columns
  const std::uint32_t *rows[2];
  for (int x0 = 0; x0 < a.width; x0 += chunk) {
    const int cols = std::min(chunk, a.width - x0);
    const int in_cols = cols + 1;
    const std::ptrdiff_t row_words = std::ptrdiff_t(in_cols) * pairs;
    auto slot = [&](int y) { return ring + (y & 1) * row_words; };
    convert_row(a.in, x0, 0, in_cols, w0.cin, slot(0));
    for (int y = 0; y < a.height; ++y) {
      convert_row(a.in, x0, y + 1, in_cols, w0.cin, slot(y + 1));
      rows[0] = slot(y);
      rows[1] = slot(y + 1);
      // The network's block 1 (16 channels: 8 pairs) with a constant stride.
      if (w0.co_stride % Z16::W == 0)
        pairs == 8 ? mosaic_row<Z16, 8>(a, m, rows, x0, cols, y) : mosaic_row<Z16, 0>(a, m, rows, x0, cols, y);
      else
        pairs == 8 ? mosaic_row<Y8, 8>(a, m, rows, x0, cols, y) : mosaic_row<Y8, 0>(a, m, rows, x0, cols, y);
    }
  }
}

constexpr detail::Bf16Entries kEntries{&conv2d, &mosaic_conv};

} // namespace
} // namespace polar::kernels::avx512_bf16
#endif

namespace polar::kernels::detail {

const Bf16Entries *avx512_bf16_entries() {
#if defined(__AVX512BF16__) && defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) &&         \
    defined(__FMA__)
  return &avx512_bf16::kEntries;
#else
  return nullptr; // this compiler/target did not build the bf16 kernels
#endif
}

} // namespace polar::kernels::detail

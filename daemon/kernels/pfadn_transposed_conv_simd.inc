// The 5x5 stride-2 transposed convolution of kernels/pfadn_layers.h for
// kernels/pfadn_layers_simd.inc: included by it inside the tier's anonymous namespace.

// The common case, cin = NV whole vectors, two output columns at a time: columns 2i and
// 2i + 1 read the same input cells i, i + 1 (and 2i + 1 also i + 2), so each input vector
// is loaded once for both; several accumulators per column keep the FMA chains short.
template <int NV>
void transposed_pairs(const TransposedConvArgs &a) {
  using V = typename SW::V;
  constexpr int A = NV < 4 ? NV : 4;
  const int cin = a.in.channels;
  for (int y = 0; y < a.out.height; ++y) {
    const int ty0 = y / 2, ty1 = (y + 3) / 2;
    float *out = a.out.at(0, y);
    for (int i = 0; 2 * i < a.out.width; ++i) {
      V even[A], odd[A];
#pragma GCC unroll 4
      for (int j = 0; j < A; ++j)
        even[j] = odd[j] = SW::zero();
      for (int ty = ty0; ty <= ty1; ++ty) {
        const int ky = y + 3 - 2 * ty;
        const float *in0 = a.in.at(i, ty), *in1 = a.in.at(i + 1, ty), *in2 = a.in.at(i + 2, ty);
        const float *k = a.kernel + std::ptrdiff_t(ky * 5) * cin; // + kx * cin
#pragma GCC unroll 16
        for (int cv = 0; cv < NV; ++cv) {
          const int o = cv * SW::W;
          const V v0 = SW::load(in0 + o), v1 = SW::load(in1 + o), v2 = SW::load(in2 + o);
          // Column 2i: cells i, i+1 with kx = 3, 1; column 2i+1: cells i, i+1, i+2 with kx = 4, 2, 0.
          even[cv % A] = SW::fma(v0, SW::load(k + 3 * cin + o), even[cv % A]);
          even[cv % A] = SW::fma(v1, SW::load(k + 1 * cin + o), even[cv % A]);
          odd[cv % A] = SW::fma(v0, SW::load(k + 4 * cin + o), odd[cv % A]);
          odd[cv % A] = SW::fma(v1, SW::load(k + 2 * cin + o), odd[cv % A]);
          odd[cv % A] = SW::fma(v2, SW::load(k + o), odd[cv % A]);
        }
      }
#pragma GCC unroll 4
      for (int j = 1; j < A; ++j) {
        even[0] = SW::add(even[0], even[j]);
        odd[0] = SW::add(odd[0], odd[j]);
      }
      out[std::ptrdiff_t(2 * i) * a.out.pixel_stride] = SW::hsum(even[0]) + a.bias;
      out[std::ptrdiff_t(2 * i + 1) * a.out.pixel_stride] = SW::hsum(odd[0]) + a.bias;
    }
  }
}

#if defined(__AVX512F__)
// AVX-512: the transposed conv as a 1x1 conv to the 25 taps, then a scatter-add.
// Per input cell, product(t) = sum_ci in(ci) * w[t][ci] for the 25 taps t = ky * 5 + kx;
// output pixel (2i + a, 2j + b) sums the products of cells (i + dx, j + dy), dx, dy in
// {0, 1, 2}, at kx = a + 3 - 2 dx, ky = b + 3 - 2 dy (kernels/pfadn_layers.h). The
// products are computed with cells across the lanes (the input cells' channels
// transposed 16 x 16 into a small block, then 25 accumulators against broadcast weights:
// no lane is wasted on the 25 taps and no horizontal sums are left), stored as 25 tap
// planes per cell row in a ring of three rows on the stack; each pair of output rows
// then reads the three rows with plain vector loads (tap plane t at cell offset dx).
// Widths beyond the ring run in column strips (two cells of overlap recomputed).
constexpr int kTcBlock = 16;                     // cells per vector
constexpr int kTcStripCells = 128;               // product cells per strip (8 blocks)
constexpr int kTcRowFloats = kTcStripCells + kTcBlock; // + one block read past the last
constexpr int kTcMaxChannels = 64;

// 16 x 16 transpose: r[k] lane j -> r[j] lane k. The zero-masked forms: GCC 12's plain
// ones pass an _mm512_undefined_ps() that -Wmaybe-uninitialized flags (GCC bug 105593).
inline void tc_transpose16(__m512 (&r)[16]) {
  __m512 t[16];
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
  // r[4 m + c], 128-bit lane L: rows 4m..4m+3 of column 4L + c.
  __m512 o[16];
#pragma GCC unroll 4
  for (int c = 0; c < 4; ++c) {
    const __m512 a = _mm512_maskz_shuffle_f32x4(0xffff, r[c], r[4 + c], 0x88), b = _mm512_maskz_shuffle_f32x4(0xffff, r[c], r[4 + c], 0xdd);
    const __m512 e = _mm512_maskz_shuffle_f32x4(0xffff, r[8 + c], r[12 + c], 0x88), f = _mm512_maskz_shuffle_f32x4(0xffff, r[8 + c], r[12 + c], 0xdd);
    o[c] = _mm512_maskz_shuffle_f32x4(0xffff, a, e, 0x88);
    o[8 + c] = _mm512_maskz_shuffle_f32x4(0xffff, a, e, 0xdd);
    o[4 + c] = _mm512_maskz_shuffle_f32x4(0xffff, b, f, 0x88);
    o[12 + c] = _mm512_maskz_shuffle_f32x4(0xffff, b, f, 0xdd);
  }
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k)
    r[k] = o[k];
}

// The 25 tap planes of `cells` input cells starting at `in` (pixel stride ps) into
// q[t * kTcRowFloats + cell], whole blocks of 16 (cells past `cells` compute zeros).
// `taps`: the weights repacked as taps[ci * 25 + t], so that the 25 broadcasts of one
// input channel address one register plus constant displacements.
inline void tc_products(const float *in, int ps, int cells, int cin, const float *taps, float *q) {
  alignas(64) float planar[kTcMaxChannels * kTcBlock];
  for (int c0 = 0; c0 < cells; c0 += kTcBlock) {
    const int n = std::min(kTcBlock, cells - c0);
    for (int cv = 0; cv < cin; cv += 16) {
      // Cells past `cells` load nothing (zero mask) from a clamped address: no branch,
      // so the 16 rows stay in registers.
      __m512 r[16];
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k)
        r[k] = _mm512_maskz_loadu_ps(k < n ? __mmask16(0xffff) : __mmask16(0),
                                     in + std::ptrdiff_t(c0 + std::min(k, n - 1)) * ps + cv);
      tc_transpose16(r);
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k)
        _mm512_store_ps(planar + (cv + k) * kTcBlock, r[k]);
    }
    __m512 acc[25];
#pragma GCC unroll 25
    for (int t = 0; t < 25; ++t)
      acc[t] = _mm512_setzero_ps();
    for (int ci = 0; ci < cin; ++ci) {
      const __m512 v = _mm512_load_ps(planar + ci * kTcBlock);
      const float *k = taps + ci * 25;
#pragma GCC unroll 25
      for (int t = 0; t < 25; ++t)
        acc[t] = _mm512_fmadd_ps(v, _mm512_set1_ps(k[t]), acc[t]);
    }
#pragma GCC unroll 25
    for (int t = 0; t < 25; ++t)
      _mm512_store_ps(q + t * kTcRowFloats + c0, acc[t]);
  }
}

// Output rows 2j (even) and 2j + 1 (odd) of `cells` output cells from the tap planes of
// cell rows j, j + 1, j + 2 (qa, qb, qc); out_even/out_odd: the rows' first pixel.
inline void tc_scatter(const float *qa, const float *qb, const float *qc, int cells, float bias, float *out_even,
                       float *out_odd) {
  const __m512i lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512i hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  const __m512 b = _mm512_set1_ps(bias);
  for (int i = 0; i < cells; i += kTcBlock) {
    auto T = [&](const float *q, int t, int dx) { return _mm512_loadu_ps(q + t * kTcRowFloats + i + dx); };
    // Even output row (ky = 3 from row j, 1 from j + 1), then odd (ky = 4, 2, 0).
    __m512 ee = _mm512_add_ps(_mm512_add_ps(T(qa, 18, 0), T(qa, 16, 1)), _mm512_add_ps(T(qb, 8, 0), T(qb, 6, 1)));
    __m512 eo = _mm512_add_ps(_mm512_add_ps(T(qa, 19, 0), T(qa, 17, 1)), T(qa, 15, 2));
    eo = _mm512_add_ps(eo, _mm512_add_ps(_mm512_add_ps(T(qb, 9, 0), T(qb, 7, 1)), T(qb, 5, 2)));
    __m512 oe = _mm512_add_ps(_mm512_add_ps(T(qa, 23, 0), T(qa, 21, 1)), _mm512_add_ps(T(qb, 13, 0), T(qb, 11, 1)));
    oe = _mm512_add_ps(oe, _mm512_add_ps(T(qc, 3, 0), T(qc, 1, 1)));
    __m512 oo = _mm512_add_ps(_mm512_add_ps(T(qa, 24, 0), T(qa, 22, 1)), T(qa, 20, 2));
    oo = _mm512_add_ps(oo, _mm512_add_ps(_mm512_add_ps(T(qb, 14, 0), T(qb, 12, 1)), T(qb, 10, 2)));
    oo = _mm512_add_ps(oo, _mm512_add_ps(_mm512_add_ps(T(qc, 4, 0), T(qc, 2, 1)), T(qc, 0, 2)));
    ee = _mm512_add_ps(ee, b);
    eo = _mm512_add_ps(eo, b);
    oe = _mm512_add_ps(oe, b);
    oo = _mm512_add_ps(oo, b);
    const int pixels = 2 * std::min(kTcBlock, cells - i);
    const __mmask16 m0 = pixels >= 16 ? __mmask16(0xffff) : __mmask16((1u << pixels) - 1u);
    const __mmask16 m1 = pixels >= 32 ? __mmask16(0xffff) : __mmask16((1u << std::max(pixels - 16, 0)) - 1u);
    _mm512_mask_storeu_ps(out_even + 2 * i, m0, _mm512_permutex2var_ps(ee, lo, eo));
    _mm512_mask_storeu_ps(out_even + 2 * i + 16, m1, _mm512_permutex2var_ps(ee, hi, eo));
    _mm512_mask_storeu_ps(out_odd + 2 * i, m0, _mm512_permutex2var_ps(oe, lo, oo));
    _mm512_mask_storeu_ps(out_odd + 2 * i + 16, m1, _mm512_permutex2var_ps(oe, hi, oo));
  }
}

bool transposed_taps(const TransposedConvArgs &a) {
  const int cin = a.in.channels;
  if (cin % 16 != 0 || cin > kTcMaxChannels || a.out.pixel_stride != 1 || a.out.width % 2 != 0 ||
      a.out.height % 2 != 0)
    return false;
  const int cells_x = a.out.width / 2, cells_y = a.out.height / 2;
  // Three rows of 25 tap planes; zeroed once so that the block read past the last
  // product cell (masked off in the store) never reads uninitialised memory.
  alignas(64) float taps[kTcMaxChannels * 25];
  for (int ci = 0; ci < cin; ++ci)
    for (int t = 0; t < 25; ++t)
      taps[ci * 25 + t] = a.kernel[std::ptrdiff_t(t) * cin + ci];
  alignas(64) float ring[3][25 * kTcRowFloats];
  std::fill(&ring[0][0], &ring[0][0] + 3 * 25 * kTcRowFloats, 0.0f);
  constexpr int kStrip = kTcStripCells - 2; // output cells per strip
  for (int s0 = 0; s0 < cells_x; s0 += kStrip) {
    const int out_cells = std::min(kStrip, cells_x - s0);
    const int in_cells = out_cells + 2;
    auto products = [&](int row) {
      tc_products(a.in.at(s0, row), a.in.pixel_stride, in_cells, cin, taps, ring[row % 3]);
    };
    products(0);
    products(1);
    for (int j = 0; j < cells_y; ++j) {
      products(j + 2);
      tc_scatter(ring[j % 3], ring[(j + 1) % 3], ring[(j + 2) % 3], out_cells, a.bias, a.out.at(2 * s0, 2 * j),
                 a.out.at(2 * s0, 2 * j + 1));
    }
  }
  return true;
}
#endif

void transposed_conv(const TransposedConvArgs &a) {
#if defined(__AVX512F__)
  if (transposed_taps(a))
    return;
#endif
  if (a.in.channels == 64 && a.out.width % 2 == 0)
    return transposed_pairs<64 / SW::W>(a);
  using V = typename SW::V;
  const int cin = a.in.channels;
  const int vectors = (cin + SW::W - 1) / SW::W;
  const int tail = cin - (vectors - 1) * SW::W;
  const typename SW::Mask tail_mask = SW::mask_first(tail);
  for (int y = 0; y < a.out.height; ++y) {
    // Taps with ky = y + 3 - 2 ty in [0, 5) (kernels/pfadn_layers.h).
    const int ty0 = y / 2, ty1 = (y + 3) / 2;
    float *out = a.out.at(0, y);
    for (int x = 0; x < a.out.width; ++x) {
      const int tx0 = x / 2, tx1 = (x + 3) / 2;
      V acc0 = SW::zero(), acc1 = SW::zero();
      for (int ty = ty0; ty <= ty1; ++ty) {
        const int ky = y + 3 - 2 * ty;
        for (int tx = tx0; tx <= tx1; ++tx) {
          const int kx = x + 3 - 2 * tx;
          const float *in = a.in.at(tx, ty);
          const float *k = a.kernel + std::ptrdiff_t(ky * 5 + kx) * cin;
          int cv = 0;
          for (; cv + 2 <= vectors - 1; cv += 2) {
            acc0 = SW::fma(SW::load(in + cv * SW::W), SW::load(k + cv * SW::W), acc0);
            acc1 = SW::fma(SW::load(in + (cv + 1) * SW::W), SW::load(k + (cv + 1) * SW::W), acc1);
          }
          for (; cv < vectors - 1; ++cv)
            acc0 = SW::fma(SW::load(in + cv * SW::W), SW::load(k + cv * SW::W), acc0);
          const float *in_tail = in + cv * SW::W, *k_tail = k + cv * SW::W;
          if (tail == SW::W)
            acc1 = SW::fma(SW::load(in_tail), SW::load(k_tail), acc1);
          else
            acc1 = SW::fma(SW::load(in_tail, tail_mask), SW::load(k_tail, tail_mask), acc1);
        }
      }
      out[x * a.out.pixel_stride] = SW::hsum(SW::add(acc0, acc1)) + a.bias;
    }
  }
}


// The mosaiced convolution of kernels/pfadn_layers.h for kernels/pfadn_layers_simd.inc: included
// by it inside the tier's anonymous namespace, after the shared helpers (store_channels).

// P pixels (P even, or 1) starting at even x0 on row y: pixel p has column parity p & 1.
// PS: the input's pixel stride when known at compile time (0: a.in.pixel_stride). With
// it the P broadcasts address in + constant displacements; with a run-time stride GCC
// needs P index registers, runs out of general registers and shuttles the offsets
// through vector registers (a vmovq per FMA).
template <class S, int NVC, int P, int PS>
inline void mosaic_block(const MosaicConvArgs &a, const ConvWeights &even, const ConvWeights &odd, int x0,
                         int y, int cv0) {
  using V = typename S::V;
  const int ps = PS > 0 ? PS : a.in.pixel_stride;
  const int co_stride = even.co_stride;
  V acc[P][NVC];
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const V be = S::load(even.bias + (cv0 + j) * S::W);
    const V bo = S::load(odd.bias + (cv0 + j) * S::W);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[p][j] = p & 1 ? bo : be;
  }
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const float *in = a.in.at(x0 + dx, y + dy);
      const std::ptrdiff_t tap = std::ptrdiff_t(dy * 2 + dx) * even.cin * co_stride + cv0 * S::W;
      const float *ke = even.kernel + tap;
      const float *ko = odd.kernel + tap;
      for (int ci = 0; ci < even.cin; ++ci, ke += co_stride, ko += co_stride) {
        V we[NVC], wo[NVC];
#pragma GCC unroll 8
        for (int j = 0; j < NVC; ++j) {
          we[j] = S::load(ke + j * S::W);
          wo[j] = S::load(ko + j * S::W);
        }
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p) {
          const V v = S::set1(in[p * ps + ci]);
#pragma GCC unroll 8
          for (int j = 0; j < NVC; ++j)
            acc[p][j] = S::fma(v, p & 1 ? wo[j] : we[j], acc[p][j]);
        }
      }
    }
  const std::ptrdiff_t row = std::ptrdiff_t(y >> 1) * a.out_cell_row_stride;
  const int parity_row = 2 * (y & 1);
  const int store_count = even.cout - cv0 * S::W;
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) {
    const int x = x0 + p;
    float *out = a.out_parity[parity_row + (x & 1)] + row + std::ptrdiff_t(x >> 1) * a.out_cell_pixel_stride;
    store_channels<S, NVC>(out + cv0 * S::W, acc[p], true, store_count);
  }
}

template <class S, int NVC, int PS>
void mosaic_rows(const MosaicConvArgs &a, int cv0) {
  constexpr int P = NVC == 1 ? S::kMosaicPixels1 : S::kMosaicPixels2;
  static_assert(P % 2 == 0, "pixel blocks start on even columns");
  for (int y = 0; y < a.height; ++y) {
    const ConvWeights &even = *a.weights[2 * (y & 1)];
    const ConvWeights &odd = *a.weights[2 * (y & 1) + 1];
    if (a.width < P) {
      int x = 0;
      for (; x + 2 <= a.width; x += 2)
        mosaic_block<S, NVC, 2, PS>(a, even, odd, x, y, cv0);
      if (x < a.width)
        mosaic_block<S, NVC, 1, PS>(a, even, odd, x, y, cv0);
      continue;
    }
    int x = 0;
    for (; x + P <= a.width; x += P)
      mosaic_block<S, NVC, P, PS>(a, even, odd, x, y, cv0);
    if (x < a.width) {
      // Blocks start on even columns (parity), so the shifted last block may end one
      // short of an odd width; that last pixel is on an even column.
      const int last = (a.width - P) & ~1;
      mosaic_block<S, NVC, P, PS>(a, even, odd, last, y, cv0);
      if (last + P < a.width)
        mosaic_block<S, NVC, 1, PS>(a, even, odd, a.width - 1, y, cv0);
    }
  }
}

// ---- rows in pairs (one output vector, 32-register tiers) ------------------------------
// Output rows y (even) and y + 1 share input row y + 1 (dy = 1 for row y, dy = 0 for row
// y + 1): one broadcast of it feeds both rows' accumulators, 3 broadcasts per 4 FMAs
// instead of 1 per FMA. Every output pixel sums its terms in the order (dx, ci, dy),
// and a row left single (odd height) runs mosaic_row_block in that same order, so a row
// computes the same bits whichever way it is covered.

// w: the four parity weights; pixel p of the block has column parity p & 1.
template <class S, int P, int PS, int ROWS>
inline void mosaic_rows_block(const MosaicConvArgs &a, const ConvWeights *const (&w)[2][2], int x0, int y,
                              int cv0) {
  using V = typename S::V;
  const int ps = PS > 0 ? PS : a.in.pixel_stride;
  const int cin = w[0][0]->cin;
  const std::ptrdiff_t cs = w[0][0]->co_stride;
  V acc[ROWS][P];
#pragma GCC unroll 2
  for (int r = 0; r < ROWS; ++r) {
    const V be = S::load(w[r][0]->bias + cv0 * S::W), bo = S::load(w[r][1]->bias + cv0 * S::W);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[r][p] = p & 1 ? bo : be;
  }
  for (int dx = 0; dx < 2; ++dx) {
    const float *in0 = a.in.at(x0 + dx, y), *in1 = a.in.at(x0 + dx, y + 1);
    const float *in2 = ROWS == 2 ? a.in.at(x0 + dx, y + 2) : in1;
    const std::ptrdiff_t t0 = std::ptrdiff_t(dx) * cin * cs + cv0 * S::W; // tap (dy = 0, dx)
    const std::ptrdiff_t t1 = std::ptrdiff_t(2 + dx) * cin * cs + cv0 * S::W; // tap (dy = 1, dx)
    for (int ci = 0; ci < cin; ++ci) {
      const std::ptrdiff_t c = ci * cs;
      {
        // Row y: dy = 0 from input row y.
        const V we = S::load(w[0][0]->kernel + t0 + c), wo = S::load(w[0][1]->kernel + t0 + c);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p)
          acc[0][p] = S::fma(S::set1(in0[p * ps + ci]), p & 1 ? wo : we, acc[0][p]);
      }
      {
        // Input row y + 1: dy = 1 for row y, dy = 0 for row y + 1.
        const V we = S::load(w[0][0]->kernel + t1 + c), wo = S::load(w[0][1]->kernel + t1 + c);
        if constexpr (ROWS == 2) {
          const V ue = S::load(w[1][0]->kernel + t0 + c), uo = S::load(w[1][1]->kernel + t0 + c);
#pragma GCC unroll 16
          for (int p = 0; p < P; ++p) {
            const V v = S::set1(in1[p * ps + ci]);
            acc[0][p] = S::fma(v, p & 1 ? wo : we, acc[0][p]);
            acc[1][p] = S::fma(v, p & 1 ? uo : ue, acc[1][p]);
          }
        } else {
#pragma GCC unroll 16
          for (int p = 0; p < P; ++p)
            acc[0][p] = S::fma(S::set1(in1[p * ps + ci]), p & 1 ? wo : we, acc[0][p]);
        }
      }
      if constexpr (ROWS == 2) {
        // Row y + 1: dy = 1 from input row y + 2.
        const V ue = S::load(w[1][0]->kernel + t1 + c), uo = S::load(w[1][1]->kernel + t1 + c);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p)
          acc[1][p] = S::fma(S::set1(in2[p * ps + ci]), p & 1 ? uo : ue, acc[1][p]);
      }
    }
  }
  const int store_count = w[0][0]->cout - cv0 * S::W;
#pragma GCC unroll 2
  for (int r = 0; r < ROWS; ++r) {
    const int row_parity = (y + r) & 1;
    const std::ptrdiff_t row = std::ptrdiff_t((y + r) >> 1) * a.out_cell_row_stride;
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p) {
      const int x = x0 + p;
      float *out = a.out_parity[2 * row_parity + (x & 1)] + row + std::ptrdiff_t(x >> 1) * a.out_cell_pixel_stride;
      V one[1] = {acc[r][p]};
      store_channels<S, 1>(out + cv0 * S::W, one, true, store_count);
    }
  }
}

// Rows [y, y + R) (R = 2: a pair starting on an even row), one output vector (cv0).
template <class S, int PS, int R>
void mosaic_cover_rows(const MosaicConvArgs &a, int y, int cv0) {
  constexpr int P = 12; // 2 x 12 accumulators + 4 weights + 1 broadcast within 32 registers
  static_assert(P % 2 == 0, "pixel blocks start on even columns");
  const ConvWeights *const w[2][2] = {{a.weights[2 * (y & 1)], a.weights[2 * (y & 1) + 1]},
                                      {a.weights[2 * ((y + 1) & 1)], a.weights[2 * ((y + 1) & 1) + 1]}};
  if (a.width < P) {
    int x = 0;
    for (; x + 2 <= a.width; x += 2)
      mosaic_rows_block<S, 2, PS, R>(a, w, x, y, cv0);
    if (x < a.width)
      mosaic_rows_block<S, 1, PS, R>(a, w, x, y, cv0);
    return;
  }
  int x = 0;
  for (; x + P <= a.width; x += P)
    mosaic_rows_block<S, P, PS, R>(a, w, x, y, cv0);
  if (x < a.width) {
    const int last = (a.width - P) & ~1; // blocks start on even columns (parity)
    mosaic_rows_block<S, P, PS, R>(a, w, last, y, cv0);
    if (last + P < a.width)
      mosaic_rows_block<S, 1, PS, R>(a, w, a.width - 1, y, cv0);
  }
}

// All rows in pairs; y = 0 is an even row (kernels/pfadn_layers.h).
template <class S, int PS>
void mosaic_row_pairs(const MosaicConvArgs &a, int cv0) {
  int y = 0;
  for (; y + 2 <= a.height; y += 2)
    mosaic_cover_rows<S, PS, 2>(a, y, cv0);
  if (y < a.height)
    mosaic_cover_rows<S, PS, 1>(a, y, cv0);
}

template <class S, int PS>
void mosaic_channel_vectors(const MosaicConvArgs &a, int vectors) {
  // The network's 16 output channels on AVX-512, block 1 (16 input channels). Block 0
  // (1 input channel) is bound by its stores, not its loads: rows one at a time.
  if constexpr (S::W == 16 && PS != 1) {
    if (vectors == 1)
      return mosaic_row_pairs<S, PS>(a, 0);
  }
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    mosaic_rows<S, 2, PS>(a, cv);
  if (cv < vectors)
    mosaic_rows<S, 1, PS>(a, cv);
}

template <class S>
bool mosaic_vectorised(const MosaicConvArgs &a) {
  const ConvWeights &w0 = *a.weights[0];
  if (w0.co_stride % S::W != 0)
    return false;
  for (const ConvWeights *w : a.weights)
    if (w->cin != w0.cin || w->cout != w0.cout || w->co_stride != w0.co_stride || w->kh != 2 || w->kw != 2)
      return false;
  const int vectors = (w0.cout + S::W - 1) / S::W;
  // The network's two blocks: the 1-channel mosaic (block 0) and 16 channels (block 1).
  if (a.in.pixel_stride == 1)
    mosaic_channel_vectors<S, 1>(a, vectors);
  else if (a.in.pixel_stride == 16)
    mosaic_channel_vectors<S, 16>(a, vectors);
  else
    mosaic_channel_vectors<S, 0>(a, vectors);
  return true;
}

void mosaic_conv(const MosaicConvArgs &a) {
  if (mosaic_vectorised<SW>(a) || mosaic_vectorised<SN>(a))
    return;
  kernels::reference::mosaic_conv(a);
}


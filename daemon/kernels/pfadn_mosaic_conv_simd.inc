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

template <class S, int PS>
void mosaic_channel_vectors(const MosaicConvArgs &a, int vectors) {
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


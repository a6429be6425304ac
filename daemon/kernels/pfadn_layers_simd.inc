// The PFADN layer kernels of kernels/pfadn_layers.h, written once over a small vector
// abstraction and included by kernels/{generic,avx2,avx512}/pfadn_layers.cpp inside
// the tier's namespace. The including file defines, before the #include, two vector
// types with the same static interface (W lanes, V, Mask, mask_first(n), zero, set1,
// load, masked load (zeros in masked lanes), store, masked store, fma, add, sub, max0,
// hsum, and the register-block sizes below):
//   SW  the tier's widest vector (16 floats on AVX-512),
//   SN  the vector for narrow channel counts (8 floats; the generic tier's 4).
// Shapes the vector paths do not cover go to the scalar reference kernels
// (kernels/reference/pfadn_layers.h).
//
// How the work maps onto registers (XNNPACK-style direct convolution):
//  - conv2d, cout > 4: vectorised over output channels; a block of P output pixels of a
//    row keeps P x NVC accumulators in registers, each weight vector loaded once per
//    (tap, input channel) and used P times against broadcast inputs. Bias, ReLU and the
//    zeroing of padding channels are fused into the single store.
//  - conv2d, cout <= 4 (the 5x5 u,v heads): vectorised over input channels with weights
//    repacked per call on the stack (a few hundred floats), reduced horizontally once
//    per output pixel and channel.
//  - mosaic_conv: like conv2d, with the even/odd-column weights of the row's parity
//    held side by side; the parity-stacked store is the output addressing (fused).
//  - transposed_conv: per output pixel the 4, 6 or 9 taps of its parity, vectorised over
//    the 64 input channels, one horizontal sum.
//  - upsample_bilinear: per output pixel, SN::W channels per vector.
// Everything has internal linkage: an inline function emitted here with AVX-512 flags
// must never be picked by the linker for another tier.

namespace {

// Stores the NVC accumulators of one pixel at `out` (bias already in), applying ReLU and
// writing exactly `count` channels (the rest of the last vector masked off).
template <class S, int NVC>
inline void store_channels(float *out, const typename S::V (&acc)[NVC], bool relu, int count) {
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const typename S::V v = relu ? S::max0(acc[j]) : acc[j];
    const int left = count - j * S::W;
    if (left >= S::W)
      S::store(out + j * S::W, v);
    else if (left > 0)
      S::store(out + j * S::W, v, S::mask_first(left));
  }
}

// Runs `wide(x)` over a row of `width` pixels in P-pixel blocks, the last block shifted
// back to end at the row's end: it recomputes a few pixels bit for bit (same operations
// in the same order), so no pixel takes the latency-bound one-at-a-time path unless
// the whole row is narrower than a block.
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

// ---- conv2d, vectorised over output channels ------------------------------------------

// P output pixels starting at (x0, y), output-channel vectors [cv0, cv0 + NVC).
template <class S, int NVC, int P>
inline void conv_block(const Conv2dArgs &a, int x0, int y, int cv0, int store_count) {
  using V = typename S::V;
  const ConvWeights &w = *a.weights;
  const int ps = a.in.pixel_stride;
  V acc[P][NVC];
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const V b = S::load(w.bias + (cv0 + j) * S::W);
#pragma GCC unroll 16
    for (int p = 0; p < P; ++p)
      acc[p][j] = b;
  }
  for (int ky = 0; ky < w.kh; ++ky)
    for (int kx = 0; kx < w.kw; ++kx) {
      const float *in = a.in.at(x0 + kx, y + ky);
      const float *k = w.kernel + std::ptrdiff_t(ky * w.kw + kx) * w.cin * w.co_stride + cv0 * S::W;
      for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride) {
        V wv[NVC];
#pragma GCC unroll 8
        for (int j = 0; j < NVC; ++j)
          wv[j] = S::load(k + j * S::W);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p) {
          const V v = S::set1(in[p * ps + ci]);
#pragma GCC unroll 8
          for (int j = 0; j < NVC; ++j)
            acc[p][j] = S::fma(v, wv[j], acc[p][j]);
        }
      }
    }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
    store_channels<S, NVC>(a.out.at(x0 + p, y) + cv0 * S::W, acc[p], a.relu, store_count);
}

template <class S, int NVC>
void conv_rows(const Conv2dArgs &a, int cv0) {
  constexpr int P = NVC == 1 ? S::kConvPixels1 : S::kConvPixels2;
  // Channels this chunk stores: real ones plus the zero padding up to the pixel stride
  // (padded weights and bias are zero, so padding lanes compute to exactly 0).
  const int store_count = std::min(NVC * S::W, a.out.pixel_stride - cv0 * S::W);
  for (int y = 0; y < a.out.height; ++y)
    cover_row<P>(
        a.out.width, [&](int x) { conv_block<S, NVC, P>(a, x, y, cv0, store_count); },
        [&](int x) { conv_block<S, NVC, 1>(a, x, y, cv0, store_count); });
}

template <class S>
bool conv_wide(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  if (w.co_stride % S::W != 0 || a.out.pixel_stride != w.co_stride)
    return false;
  const int vectors = w.co_stride / S::W;
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    conv_rows<S, 2>(a, cv);
  if (cv < vectors)
    conv_rows<S, 1>(a, cv);
  return true;
}

// ---- conv2d, vectorised over input channels (few outputs) -----------------------------

constexpr int kNarrowMaxTaps = 49;     // up to 7x7
constexpr int kNarrowMaxInChannels = 64;
constexpr int kNarrowMaxInVectors = kNarrowMaxInChannels / SN::W;

// CO output channels (cout <= CO; the surplus ones compute zeros and are not stored).
template <int CO, int P>
inline void narrow_block(const Conv2dArgs &a, const float *packed, int in_vectors, int x0, int y) {
  using V = typename SN::V;
  const ConvWeights &w = *a.weights;
  const int ps = a.in.pixel_stride;
  const int tail = w.cin - (in_vectors - 1) * SN::W;
  const typename SN::Mask tail_mask = SN::mask_first(tail);
  V acc[P][CO];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
#pragma GCC unroll 4
    for (int c = 0; c < CO; ++c)
      acc[p][c] = SN::zero();
  const float *k = packed;
  for (int ky = 0; ky < w.kh; ++ky)
    for (int kx = 0; kx < w.kw; ++kx) {
      const float *in = a.in.at(x0 + kx, y + ky);
      for (int cv = 0; cv < in_vectors; ++cv, k += CO * SN::W) {
        V wv[CO];
#pragma GCC unroll 4
        for (int c = 0; c < CO; ++c)
          wv[c] = SN::load(k + c * SN::W);
        const bool last = cv + 1 == in_vectors;
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p) {
          const float *src = in + p * ps + cv * SN::W;
          const V v = last && tail < SN::W ? SN::load(src, tail_mask) : SN::load(src);
#pragma GCC unroll 4
          for (int c = 0; c < CO; ++c)
            acc[p][c] = SN::fma(v, wv[c], acc[p][c]);
        }
      }
    }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p) {
    float *out = a.out.at(x0 + p, y);
    for (int c = 0; c < w.cout; ++c) {
      const float r = SN::hsum(acc[p][c]) + w.bias[c];
      out[c] = a.relu && r < 0.0f ? 0.0f : r;
    }
    for (int c = w.cout; c < a.out.pixel_stride; ++c)
      out[c] = 0.0f;
  }
}

template <int CO>
void narrow_rows(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  const int in_vectors = (w.cin + SN::W - 1) / SN::W;
  // packed[tap][in vector][co][SN::W lanes], zeros past cin.
  alignas(64) float packed[kNarrowMaxTaps * kNarrowMaxInVectors * CO * SN::W];
  float *dst = packed;
  for (int tap = 0; tap < w.kh * w.kw; ++tap)
    for (int cv = 0; cv < in_vectors; ++cv)
      for (int c = 0; c < CO; ++c)
        for (int lane = 0; lane < SN::W; ++lane, ++dst) {
          const int ci = cv * SN::W + lane;
          *dst = c < w.cout && ci < w.cin ? w.kernel[std::ptrdiff_t(tap * w.cin + ci) * w.co_stride + c] : 0.0f;
        }
  constexpr int P = SN::kNarrowPixels;
  for (int y = 0; y < a.out.height; ++y)
    cover_row<P>(
        a.out.width, [&](int x) { narrow_block<CO, P>(a, packed, in_vectors, x, y); },
        [&](int x) { narrow_block<CO, 1>(a, packed, in_vectors, x, y); });
}

// The u,v heads on a tier whose wide vector holds two narrow ones (AVX-512: 16 = 2 x 8):
// with exactly SN::W input channels per pixel, one wide load holds two neighbouring
// pixels, so each FMA serves two output pixels; the halves are reduced separately.
// P pixel pairs per block, 2 output channels.
template <class Wide, int P>
inline void paired_block(const Conv2dArgs &a, const float *packed, int x0, int y) {
  using V = typename Wide::V;
  const ConvWeights &w = *a.weights;
  V acc[P][2];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
    acc[p][0] = acc[p][1] = Wide::zero();
  const float *k = packed;
  for (int ky = 0; ky < w.kh; ++ky)
    for (int kx = 0; kx < w.kw; ++kx, k += 2 * Wide::W) {
      const V w0 = Wide::load(k), w1 = Wide::load(k + Wide::W);
      const float *in = a.in.at(x0 + kx, y + ky);
#pragma GCC unroll 16
      for (int p = 0; p < P; ++p) {
        const V v = Wide::load(in + 2 * p * SN::W);
        acc[p][0] = Wide::fma(v, w0, acc[p][0]);
        acc[p][1] = Wide::fma(v, w1, acc[p][1]);
      }
    }
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
    for (int half = 0; half < 2; ++half) {
      float *out = a.out.at(x0 + 2 * p + half, y);
      for (int c = 0; c < w.cout; ++c) {
        const float r = SN::hsum(Wide::half(acc[p][c], half)) + w.bias[c];
        out[c] = a.relu && r < 0.0f ? 0.0f : r;
      }
      for (int c = w.cout; c < a.out.pixel_stride; ++c)
        out[c] = 0.0f;
    }
}

template <class Wide>
bool conv_paired(const Conv2dArgs &a) {
  if constexpr (Wide::W != 2 * SN::W) {
    return false; // this tier's wide vector is its narrow one
  } else {
  const ConvWeights &w = *a.weights;
  if (w.cin != SN::W || a.in.pixel_stride != SN::W || w.cout > 2 || w.kh * w.kw > kNarrowMaxTaps ||
      a.out.pixel_stride < w.cout || a.out.width < 2)
    return false;
  // packed[tap][co][both halves: the same SN::W weights twice]
  alignas(64) float packed[kNarrowMaxTaps * 2 * Wide::W];
  float *dst = packed;
  for (int tap = 0; tap < w.kh * w.kw; ++tap)
    for (int c = 0; c < 2; ++c)
      for (int lane = 0; lane < Wide::W; ++lane, ++dst)
        *dst = c < w.cout ? w.kernel[std::ptrdiff_t(tap * w.cin + lane % SN::W) * w.co_stride + c] : 0.0f;
  constexpr int P = Wide::kPairedPixelPairs;
  for (int y = 0; y < a.out.height; ++y) {
    // Pairs of pixels; an odd width ends with one pair shifted back by a pixel.
    auto pair_block = [&](int x) { paired_block<Wide, 1>(a, packed, x, y); };
    cover_row<2 * P>(
        a.out.width, [&](int x) { paired_block<Wide, P>(a, packed, x, y); },
        [&](int x) {
          if (x % 2 == 0)
            pair_block(std::min(x, a.out.width - 2));
        });
  }
  return true;
  }
}

bool conv_narrow(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  if (conv_paired<SW>(a))
    return true;
  if (w.cout > 4 || w.kh * w.kw > kNarrowMaxTaps || w.cin > kNarrowMaxInChannels ||
      a.out.pixel_stride < w.cout)
    return false;
  if (w.cout <= 2)
    narrow_rows<2>(a);
  else
    narrow_rows<4>(a);
  return true;
}

void conv2d(const Conv2dArgs &a) {
  if (conv_narrow(a) || conv_wide<SW>(a) || conv_wide<SN>(a))
    return;
  kernels::reference::conv2d(a);
}

// ---- mosaiced convolution --------------------------------------------------------------

// P pixels (P even, or 1) starting at even x0 on row y: pixel p has column parity p & 1.
template <class S, int NVC, int P>
inline void mosaic_block(const MosaicConvArgs &a, const ConvWeights &even, const ConvWeights &odd, int x0,
                         int y, int cv0) {
  using V = typename S::V;
  const int ps = a.in.pixel_stride;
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

template <class S, int NVC>
void mosaic_rows(const MosaicConvArgs &a, int cv0) {
  constexpr int P = NVC == 1 ? S::kMosaicPixels1 : S::kMosaicPixels2;
  static_assert(P % 2 == 0, "pixel blocks start on even columns");
  for (int y = 0; y < a.height; ++y) {
    const ConvWeights &even = *a.weights[2 * (y & 1)];
    const ConvWeights &odd = *a.weights[2 * (y & 1) + 1];
    if (a.width < P) {
      int x = 0;
      for (; x + 2 <= a.width; x += 2)
        mosaic_block<S, NVC, 2>(a, even, odd, x, y, cv0);
      if (x < a.width)
        mosaic_block<S, NVC, 1>(a, even, odd, x, y, cv0);
      continue;
    }
    int x = 0;
    for (; x + P <= a.width; x += P)
      mosaic_block<S, NVC, P>(a, even, odd, x, y, cv0);
    if (x < a.width) {
      // Blocks start on even columns (parity), so the shifted last block may end one
      // short of an odd width; that last pixel is on an even column.
      const int last = (a.width - P) & ~1;
      mosaic_block<S, NVC, P>(a, even, odd, last, y, cv0);
      if (last + P < a.width)
        mosaic_block<S, NVC, 1>(a, even, odd, a.width - 1, y, cv0);
    }
  }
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
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    mosaic_rows<S, 2>(a, cv);
  if (cv < vectors)
    mosaic_rows<S, 1>(a, cv);
  return true;
}

void mosaic_conv(const MosaicConvArgs &a) {
  if (mosaic_vectorised<SW>(a) || mosaic_vectorised<SN>(a))
    return;
  kernels::reference::mosaic_conv(a);
}

// ---- transposed convolution ------------------------------------------------------------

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

void transposed_conv(const TransposedConvArgs &a) {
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

// ---- bilinear upsampling ---------------------------------------------------------------

void upsample_bilinear(const UpsampleArgs &a) {
  using V = typename SN::V;
  const int channels = a.in.channels;
  const int vectors = (channels + SN::W - 1) / SN::W;
  const int out_vectors = a.out.pixel_stride / SN::W;
  if (a.out.pixel_stride % SN::W != 0 || out_vectors < vectors) {
    kernels::reference::upsample_bilinear(a);
    return;
  }
  const int tail = channels - (vectors - 1) * SN::W;
  const typename SN::Mask tail_mask = SN::mask_first(tail);
  for (int y = 0; y < a.out.height; ++y) {
    const V fy = SN::set1(a.fy[y]);
    for (int x = 0; x < a.out.width; ++x) {
      const V fx = SN::set1(a.fx[x]);
      const float *tl = a.in.at(a.x0[x], a.y0[y]);
      const float *tr = a.in.at(a.x1[x], a.y0[y]);
      const float *bl = a.in.at(a.x0[x], a.y1[y]);
      const float *br = a.in.at(a.x1[x], a.y1[y]);
      float *out = a.out.at(x, y);
      for (int cv = 0; cv < vectors; ++cv) {
        const int o = cv * SN::W;
        const bool partial = cv + 1 == vectors && tail < SN::W;
        auto load = [&](const float *p) { return partial ? SN::load(p + o, tail_mask) : SN::load(p + o); };
        const V t = load(tl), b = load(bl);
        // lerp(a, b, f) = a + (b - a) * f, in the reference's order of operations.
        const V top = SN::fma(SN::sub(load(tr), t), fx, t);
        const V bottom = SN::fma(SN::sub(load(br), b), fx, b);
        SN::store(out + o, SN::fma(SN::sub(bottom, top), fy, top)); // masked lanes are 0
      }
      for (int cv = vectors; cv < out_vectors; ++cv)
        SN::store(out + cv * SN::W, SN::zero());
    }
  }
}

} // namespace

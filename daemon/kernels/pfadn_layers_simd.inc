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
//  - conv2d_planar (and conv2d_planar_to_hwc with <= 12 outputs): pixels across the
//    lanes; a block of 12 (8, 4) output channels x NP vectors of SW::W pixels, input
//    vectors loaded once per (tap, input channel), weights broadcast; the HWC variant
//    stores through a small buffer. conv2d_planar_to_hwc with more outputs (12 -> 64):
//    like conv2d, the inputs broadcast from the planes.
//  - conv2d_hwc_to_planar: 1x1 on a tier with an in-register transpose (AVX-512): the
//    HWC input transposed per pixel block into an L1 buffer, then the planar block;
//    otherwise like conv2d with a transposing store.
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

// ---- planar convs: pixels across the lanes ---------------------------------------------
//
// A block is CO output channels x NP vectors of SW::W pixels of one output row: CO x NP
// accumulators; per (tap, input channel) NP input vectors are loaded once and each of the
// CO weights is one broadcast (a memory operand on AVX-512) used NP times. The output
// channels go in groups of 12, 8 and 4; group [g, g + CO) reads the weights of channels
// up to g + CO - 1 even where the group holds fewer real channels: g is a multiple of 4
// and the group only takes CO = 12 (8) with more than 8 (4) channels left, so those
// reads stay inside co_stride = round_up_channels(cout), where the padding weights are
// zero (the surplus accumulators are never stored).

template <class S, int CO>
constexpr int planar_vectors() {
  return CO == 12 ? S::kPlanarVectors12 : CO == 8 ? S::kPlanarVectors8 : S::kPlanarVectors4;
}

template <int N>
using IntC = std::integral_constant<int, N>;

// f(IntC<CO>, g, n) for the channel groups covering [0, cout): n real channels of CO.
template <class F>
inline void for_each_co_group(int cout, F &&f) {
  for (int g = 0; g < cout;) {
    const int left = cout - g;
    if (left > 8) {
      f(IntC<12>{}, g, std::min(left, 12));
      g += 12;
    } else if (left > 4) {
      f(IntC<8>{}, g, left);
      g += 8;
    } else {
      f(IntC<4>{}, g, left);
      g += 4;
    }
  }
}

// The accumulators of the block at (x0, y); Masked: one vector whose first lanes of
// `m` are the row (a row narrower than a vector), the other lanes load as zeros.
template <class S, int CO, int NP, bool Masked>
inline void planar_accumulate(const ConstPlanarView &in, const ConvWeights &w, int g, int x0, int y,
                              typename S::V (&acc)[CO][NP], typename S::Mask m) {
  using V = typename S::V;
#pragma GCC unroll 16
  for (int co = 0; co < CO; ++co) {
    const V b = S::set1(w.bias[g + co]);
#pragma GCC unroll 4
    for (int v = 0; v < NP; ++v)
      acc[co][v] = b;
  }
  for (int ky = 0; ky < w.kh; ++ky)
    for (int kx = 0; kx < w.kw; ++kx) {
      const float *k = w.kernel + std::ptrdiff_t(ky * w.kw + kx) * w.cin * w.co_stride + g;
      const float *src = in.at(x0 + kx, y + ky);
      for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride, src += in.plane_stride) {
        V iv[NP];
#pragma GCC unroll 4
        for (int v = 0; v < NP; ++v)
          iv[v] = Masked ? S::load(src + v * S::W, m) : S::load(src + v * S::W);
#pragma GCC unroll 16
        for (int co = 0; co < CO; ++co) {
          const V wv = S::set1(k[co]);
#pragma GCC unroll 4
          for (int v = 0; v < NP; ++v)
            acc[co][v] = S::fma(iv[v], wv, acc[co][v]);
        }
      }
    }
}

// Runs block(IntC<NP'>, x0, masked) over an output row: blocks of NP vectors, then single
// vectors, the last one shifted back to end at the row's end (it recomputes pixels bit
// for bit: the same operations in the same order); a row narrower than one vector is
// one masked vector.
template <class S, int NP, class Block>
inline void planar_row(int width, Block &&block) {
  if (width < S::W) {
    block(IntC<1>{}, 0, true);
    return;
  }
  int x = 0;
  for (; x + NP * S::W <= width; x += NP * S::W)
    block(IntC<NP>{}, x, false);
  for (; x + S::W <= width; x += S::W)
    block(IntC<1>{}, x, false);
  if (x < width)
    block(IntC<1>{}, width - S::W, false);
}

// Two rows' tails in one vector: lanes [0, r) are row y from x = xt, lanes [h, h + r)
// row y + 1 from the same x (h = S::W / 2, r <= h), on a tier with a merging masked load
// (AVX-512). Rows of 64 + r cells would otherwise pay a whole vector per row for r
// pixels; the lanes compute exactly what the one-row blocks compute.
template <class S, int CO>
inline void planar_accumulate_tails(const ConstPlanarView &in, const ConvWeights &w, int g, int xt, int y,
                                    typename S::V (&acc)[CO], typename S::Mask lo, typename S::Mask hi) {
  using V = typename S::V;
#pragma GCC unroll 16
  for (int co = 0; co < CO; ++co)
    acc[co] = S::set1(w.bias[g + co]);
  for (int ky = 0; ky < w.kh; ++ky)
    for (int kx = 0; kx < w.kw; ++kx) {
      const float *k = w.kernel + std::ptrdiff_t(ky * w.kw + kx) * w.cin * w.co_stride + g;
      const float *src0 = in.at(xt + kx, y + ky);
      const float *src1 = in.at(xt + kx - S::W / 2, y + 1 + ky);
      for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride, src0 += in.plane_stride, src1 += in.plane_stride) {
        const V iv = S::load_merge(S::load(src0, lo), src1, hi);
#pragma GCC unroll 16
        for (int co = 0; co < CO; ++co)
          acc[co] = S::fma(iv, S::set1(k[co]), acc[co]);
      }
    }
}

template <class S>
constexpr bool has_load_merge = requires(typename S::V v, const float *p, typename S::Mask m) { S::load_merge(v, p, m); };

template <class S>
void conv2d_planar_tier(const PlanarConvArgs &a) {
  const ConvWeights &w = *a.weights;
  const int width = a.out.width;
  const typename S::Mask narrow = S::mask_first(width);
  const int r = width % S::W;
  const bool pair_tails = has_load_merge<S> && width >= S::W && r > 0 && r <= S::W / 2;
  typename S::Mask lo{}, hi{};
  if constexpr (has_load_merge<S>) {
    lo = S::mask_first(r);
    hi = S::mask_range(S::W / 2, r);
  }
  // One output row, without its tail when `tail` is false.
  auto row = [&](int y, bool tail) {
    for_each_co_group(w.cout, [&](auto co_c, int g, int n) {
      constexpr int CO = decltype(co_c)::value;
      planar_row<S, planar_vectors<S, CO>()>(tail ? width : width - r, [&](auto np_c, int x0, bool masked) {
        constexpr int NP = decltype(np_c)::value;
        typename S::V acc[CO][NP];
        if (masked)
          planar_accumulate<S, CO, NP, true>(a.in, w, g, x0, y, acc, narrow);
        else
          planar_accumulate<S, CO, NP, false>(a.in, w, g, x0, y, acc, narrow);
#pragma GCC unroll 16
        for (int co = 0; co < CO; ++co) {
          if (co >= n)
            break;
#pragma GCC unroll 4
          for (int v = 0; v < NP; ++v) {
            const typename S::V res = a.relu ? S::max0(acc[co][v]) : acc[co][v];
            float *o = a.out.at(x0 + v * S::W, y, g + co);
            if (masked)
              S::store(o, res, narrow);
            else
              S::store(o, res);
          }
        }
      });
    });
  };
  for (int y = 0; y < a.out.height;) {
    if (!pair_tails || y + 1 == a.out.height) {
      row(y++, true);
      continue;
    }
    row(y, false);
    row(y + 1, false);
    if constexpr (has_load_merge<S>) {
      const int xt = width - r;
      for_each_co_group(w.cout, [&](auto co_c, int g, int n) {
        constexpr int CO = decltype(co_c)::value;
        typename S::V acc[CO];
        planar_accumulate_tails<S, CO>(a.in, w, g, xt, y, acc, lo, hi);
#pragma GCC unroll 16
        for (int co = 0; co < CO; ++co) {
          if (co >= n)
            break;
          const typename S::V res = a.relu ? S::max0(acc[co]) : acc[co];
          S::store(a.out.at(xt, y, g + co), res, lo);
          S::store(a.out.at(xt - S::W / 2, y + 1, g + co), res, hi);
        }
      });
    }
    y += 2;
  }
}

void conv2d_planar(const PlanarConvArgs &a) { conv2d_planar_tier<SW>(a); }

// planar -> HWC with few output channels: the planar block, stored through a small
// buffer that turns channel vectors into pixels.
void conv2d_planar_to_hwc_few(const PlanarToHwcConvArgs &a) {
  using S = SW;
  const ConvWeights &w = *a.weights;
  const typename S::Mask narrow = S::mask_first(a.out.width);
  for (int y = 0; y < a.out.height; ++y)
    for_each_co_group(w.cout, [&](auto co_c, int g, int n) {
      constexpr int CO = decltype(co_c)::value;
      const bool last_group = g + n == w.cout;
      planar_row<S, planar_vectors<S, CO>()>(a.out.width, [&](auto np_c, int x0, bool masked) {
        constexpr int NP = decltype(np_c)::value;
        typename S::V acc[CO][NP];
        if (masked)
          planar_accumulate<S, CO, NP, true>(a.in, w, g, x0, y, acc, narrow);
        else
          planar_accumulate<S, CO, NP, false>(a.in, w, g, x0, y, acc, narrow);
        alignas(64) float tmp[CO][NP * S::W];
#pragma GCC unroll 16
        for (int co = 0; co < CO; ++co)
#pragma GCC unroll 4
          for (int v = 0; v < NP; ++v)
            S::store(&tmp[co][v * S::W], a.relu ? S::max0(acc[co][v]) : acc[co][v]);
        const int pixels = masked ? a.out.width : NP * S::W;
        for (int p = 0; p < pixels; ++p) {
          float *o = a.out.at(x0 + p, y) + g;
          for (int co = 0; co < n; ++co)
            o[co] = tmp[co][p];
          if (last_group)
            for (int c = n; c < a.out.pixel_stride - g; ++c)
              o[c] = 0.0f;
        }
      });
    });
}

// planar -> HWC with many output channels (int.expand, 12 -> 64): vectorised over output
// channels like conv_block, the inputs broadcast from the planes.
template <class S, int NVC, int P>
inline void planar_to_hwc_block(const PlanarToHwcConvArgs &a, int x0, int y, int cv0, int store_count) {
  using V = typename S::V;
  const ConvWeights &w = *a.weights;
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
      for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride, in += a.in.plane_stride) {
        V wv[NVC];
#pragma GCC unroll 8
        for (int j = 0; j < NVC; ++j)
          wv[j] = S::load(k + j * S::W);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p) {
          const V v = S::set1(in[p]);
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
void planar_to_hwc_rows(const PlanarToHwcConvArgs &a, int cv0) {
  constexpr int P = NVC == 1 ? S::kConvPixels1 : S::kConvPixels2;
  const int store_count = std::min(NVC * S::W, a.out.pixel_stride - cv0 * S::W);
  for (int y = 0; y < a.out.height; ++y)
    cover_row<P>(
        a.out.width, [&](int x) { planar_to_hwc_block<S, NVC, P>(a, x, y, cv0, store_count); },
        [&](int x) { planar_to_hwc_block<S, NVC, 1>(a, x, y, cv0, store_count); });
}

void conv2d_planar_to_hwc(const PlanarToHwcConvArgs &a) {
  const ConvWeights &w = *a.weights;
  if (w.cout <= 12) {
    conv2d_planar_to_hwc_few(a);
    return;
  }
  if (w.co_stride % SW::W != 0 || a.out.pixel_stride != w.co_stride) {
    kernels::reference::conv2d_planar_to_hwc(a);
    return;
  }
  const int vectors = w.co_stride / SW::W;
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    planar_to_hwc_rows<SW, 2>(a, cv);
  if (cv < vectors)
    planar_to_hwc_rows<SW, 1>(a, cv);
}

// HWC -> planar (the merged 1x1 64 -> 24 on the parity cube): vectorised over output
// channels like conv_block (the HWC input is a broadcast per pixel and channel), the last
// channel vector masked to cout; the accumulators go out through a small buffer that
// turns pixels into channel rows.
template <class S, int NVC, int P>
inline void hwc_to_planar_block(const HwcToPlanarConvArgs &a, int x0, int y, int cv0,
                                const typename S::Mask (&wmask)[NVC], int pixels) {
  using V = typename S::V;
  const ConvWeights &w = *a.weights;
  const int ps = a.in.pixel_stride;
  V acc[P][NVC];
#pragma GCC unroll 8
  for (int j = 0; j < NVC; ++j) {
    const V b = S::load(w.bias + (cv0 + j) * S::W, wmask[j]);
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
          wv[j] = S::load(k + j * S::W, wmask[j]);
#pragma GCC unroll 16
        for (int p = 0; p < P; ++p) {
          const V v = S::set1(in[p * ps + ci]);
#pragma GCC unroll 8
          for (int j = 0; j < NVC; ++j)
            acc[p][j] = S::fma(v, wv[j], acc[p][j]);
        }
      }
    }
  alignas(64) float tmp[P][NVC * S::W];
#pragma GCC unroll 16
  for (int p = 0; p < P; ++p)
#pragma GCC unroll 8
    for (int j = 0; j < NVC; ++j)
      S::store(&tmp[p][j * S::W], a.relu ? S::max0(acc[p][j]) : acc[p][j]);
  const int channels = std::min(NVC * S::W, w.cout - cv0 * S::W);
  for (int c = 0; c < channels; ++c) {
    float *o = a.out.at(x0, y, cv0 * S::W + c);
    for (int p = 0; p < pixels; ++p)
      o[p] = tmp[p][c];
  }
}

template <class S, int NVC>
void hwc_to_planar_rows(const HwcToPlanarConvArgs &a, int cv0) {
  constexpr int P = NVC == 1 ? S::kConvPixels1 : S::kConvPixels2;
  typename S::Mask wmask[NVC];
  for (int j = 0; j < NVC; ++j)
    wmask[j] = S::mask_first(std::max(std::min(a.weights->cout - (cv0 + j) * S::W, S::W), 0));
  for (int y = 0; y < a.out.height; ++y)
    cover_row<P>(
        a.out.width, [&](int x) { hwc_to_planar_block<S, NVC, P>(a, x, y, cv0, wmask, P); },
        [&](int x) { hwc_to_planar_block<S, NVC, 1>(a, x, y, cv0, wmask, 1); });
}

// The 1x1 HWC -> planar conv on a tier that can transpose S::W x S::W floats in registers
// (AVX-512): per block of pixels the input channels are transposed into a small planar
// buffer (L1), then the planar block runs on it: no lane is wasted on the 24 = 16 + 8
// output channels and the output vectors are stored straight into the planes.
constexpr int kTransposeMaxInChannels = 64;
constexpr int kTransposePixelVectors = 2;

template <class S>
bool hwc_to_planar_transposed(const HwcToPlanarConvArgs &a) {
  if constexpr (!requires(typename S::V (&r)[S::W]) { S::transpose(r); }) {
    return false;
  } else {
    using V = typename S::V;
    const ConvWeights &w = *a.weights;
    if (w.kh != 1 || w.kw != 1 || w.cin > kTransposeMaxInChannels || a.out.width < S::W)
      return false;
    constexpr int NB = kTransposePixelVectors * S::W; // pixels of the widest block
    alignas(64) float buf[kTransposeMaxInChannels * NB]; // [ci][NB]
    ConstPlanarView bv;
    bv.data = buf;
    bv.width = NB;
    bv.height = 1;
    bv.channels = w.cin;
    bv.row_stride = NB;
    bv.plane_stride = NB;
    const int ci_vectors = (w.cin + S::W - 1) / S::W;
    const typename S::Mask unused = S::mask_first(S::W);
    for (int y = 0; y < a.out.height; ++y)
      planar_row<S, kTransposePixelVectors>(a.out.width, [&](auto np_c, int x0, bool) {
        constexpr int NP = decltype(np_c)::value;
#pragma GCC unroll 2
        for (int v = 0; v < NP; ++v)
          for (int cv = 0; cv < ci_vectors; ++cv) {
            const int channels = std::min(S::W, w.cin - cv * S::W);
            const typename S::Mask m = S::mask_first(channels); // the pixel's padding lanes may hold anything
            V r[S::W];
#pragma GCC unroll 16
            for (int p = 0; p < S::W; ++p) {
              const float *src = a.in.at(x0 + v * S::W + p, y) + cv * S::W;
              // The cube of a tile outgrows L2: fetch the next block's line of this one.
              __builtin_prefetch(src + std::ptrdiff_t(NB) * a.in.pixel_stride);
              r[p] = S::load(src, m);
            }
            S::transpose(r);
            for (int c = 0; c < channels; ++c)
              S::store(buf + (cv * S::W + c) * NB + v * S::W, r[c]);
          }
        for_each_co_group(w.cout, [&](auto co_c, int g, int n) {
          constexpr int CO = decltype(co_c)::value;
          V acc[CO][NP];
          planar_accumulate<S, CO, NP, false>(bv, w, g, 0, 0, acc, unused);
#pragma GCC unroll 16
          for (int co = 0; co < CO; ++co) {
            if (co >= n)
              break;
#pragma GCC unroll 2
            for (int v = 0; v < NP; ++v)
              S::store(a.out.at(x0 + v * S::W, y, g + co), a.relu ? S::max0(acc[co][v]) : acc[co][v]);
          }
        });
      });
    return true;
  }
}

void conv2d_hwc_to_planar(const HwcToPlanarConvArgs &a) {
  if (hwc_to_planar_transposed<SW>(a))
    return;
  const int vectors = (a.weights->cout + SW::W - 1) / SW::W;
  int cv = 0;
  for (; cv + 2 <= vectors; cv += 2)
    hwc_to_planar_rows<SW, 2>(a, cv);
  if (cv < vectors)
    hwc_to_planar_rows<SW, 1>(a, cv);
}

// ---- mosaiced convolution and transposed convolution (their own files) ----------------

#include "kernels/pfadn_mosaic_conv_simd.inc"
#include "kernels/pfadn_transposed_conv_simd.inc"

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

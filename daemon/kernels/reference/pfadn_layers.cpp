#include "kernels/reference/pfadn_layers.h"

#include <algorithm>
#include <cstddef>

namespace polar::kernels {

namespace reference {

namespace {
// Accumulators for the widest output of any layer (64 channels), on the stack.
constexpr int kMaxChannels = 64;
} // namespace

void conv2d(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  float acc[kMaxChannels];
  for (int y = 0; y < a.out.height; ++y)
    for (int x = 0; x < a.out.width; ++x) {
      for (int co = 0; co < w.cout; ++co)
        acc[co] = w.bias[co];
      for (int ky = 0; ky < w.kh; ++ky)
        for (int kx = 0; kx < w.kw; ++kx) {
          const float *in = a.in.at(x + kx, y + ky);
          const float *k = w.kernel + std::ptrdiff_t(ky * w.kw + kx) * w.cin * w.co_stride;
          for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride) {
            const float v = in[ci];
            for (int co = 0; co < w.cout; ++co)
              acc[co] += v * k[co];
          }
        }
      float *out = a.out.at(x, y);
      for (int co = 0; co < w.cout; ++co)
        out[co] = a.relu ? std::max(acc[co], 0.0f) : acc[co];
      for (int co = w.cout; co < a.out.pixel_stride; ++co)
        out[co] = 0.0f;
    }
}

void mosaic_conv(const MosaicConvArgs &a) {
  float acc[kMaxChannels];
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int p = 2 * (y & 1) + (x & 1);
      const ConvWeights &w = *a.weights[p];
      for (int co = 0; co < w.cout; ++co)
        acc[co] = w.bias[co];
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const float *in = a.in.at(x + dx, y + dy);
          const float *k = w.kernel + std::ptrdiff_t(dy * 2 + dx) * w.cin * w.co_stride;
          for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride) {
            const float v = in[ci];
            for (int co = 0; co < w.cout; ++co)
              acc[co] += v * k[co];
          }
        }
      float *out = a.out_parity[p] + std::ptrdiff_t(y >> 1) * a.out_cell_row_stride +
                   std::ptrdiff_t(x >> 1) * a.out_cell_pixel_stride;
      for (int co = 0; co < w.cout; ++co)
        out[co] = std::max(acc[co], 0.0f);
    }
}

void transposed_conv(const TransposedConvArgs &a) {
  const int cin = a.in.channels;
  for (int y = 0; y < a.out.height; ++y)
    for (int x = 0; x < a.out.width; ++x) {
      float acc = a.bias;
      // Taps with ky = y + 3 - 2 ty in [0, 5): ty from ceil((y - 1) / 2) = y / 2 to (y + 3) / 2.
      for (int ty = y / 2; ty <= (y + 3) / 2; ++ty) {
        const int ky = y + 3 - 2 * ty;
        for (int tx = x / 2; tx <= (x + 3) / 2; ++tx) {
          const int kx = x + 3 - 2 * tx;
          const float *in = a.in.at(tx, ty);
          const float *k = a.kernel + std::ptrdiff_t(ky * 5 + kx) * cin;
          for (int ci = 0; ci < cin; ++ci)
            acc += in[ci] * k[ci];
        }
      }
      *a.out.at(x, y) = acc;
    }
}

void upsample_bilinear(const UpsampleArgs &a) {
  const int channels = a.in.channels;
  for (int y = 0; y < a.out.height; ++y)
    for (int x = 0; x < a.out.width; ++x) {
      const float *tl = a.in.at(a.x0[x], a.y0[y]);
      const float *tr = a.in.at(a.x1[x], a.y0[y]);
      const float *bl = a.in.at(a.x0[x], a.y1[y]);
      const float *br = a.in.at(a.x1[x], a.y1[y]);
      float *out = a.out.at(x, y);
      for (int c = 0; c < channels; ++c) {
        const float top = tl[c] + (tr[c] - tl[c]) * a.fx[x];
        const float bottom = bl[c] + (br[c] - bl[c]) * a.fx[x];
        out[c] = top + (bottom - top) * a.fy[y];
      }
      for (int c = channels; c < a.out.pixel_stride; ++c)
        out[c] = 0.0f;
    }
}

namespace {
// conv2d's loop nest (same order of operations) over any input and output layout:
// in(x, y, ci) reads an input value, out(x, y) the output pixel's channel writer.
template <class In, class Out>
void conv_layouts(const ConvWeights &w, int width, int height, bool relu, In in, Out out) {
  float acc[kMaxChannels];
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      for (int co = 0; co < w.cout; ++co)
        acc[co] = w.bias[co];
      for (int ky = 0; ky < w.kh; ++ky)
        for (int kx = 0; kx < w.kw; ++kx) {
          const float *k = w.kernel + std::ptrdiff_t(ky * w.kw + kx) * w.cin * w.co_stride;
          for (int ci = 0; ci < w.cin; ++ci, k += w.co_stride) {
            const float v = in(x + kx, y + ky, ci);
            for (int co = 0; co < w.cout; ++co)
              acc[co] += v * k[co];
          }
        }
      for (int co = 0; co < w.cout; ++co)
        acc[co] = relu ? std::max(acc[co], 0.0f) : acc[co];
      out(x, y, acc);
    }
}
} // namespace

void conv2d_planar(const PlanarConvArgs &a) {
  conv_layouts(
      *a.weights, a.out.width, a.out.height, a.relu, [&](int x, int y, int c) { return *a.in.at(x, y, c); },
      [&](int x, int y, const float *acc) {
        for (int co = 0; co < a.weights->cout; ++co)
          *a.out.at(x, y, co) = acc[co];
      });
}

void conv2d_hwc_to_planar(const HwcToPlanarConvArgs &a) {
  conv_layouts(
      *a.weights, a.out.width, a.out.height, a.relu, [&](int x, int y, int c) { return a.in.at(x, y)[c]; },
      [&](int x, int y, const float *acc) {
        for (int co = 0; co < a.weights->cout; ++co)
          *a.out.at(x, y, co) = acc[co];
      });
}

void conv2d_planar_to_hwc(const PlanarToHwcConvArgs &a) {
  conv_layouts(
      *a.weights, a.out.width, a.out.height, a.relu, [&](int x, int y, int c) { return *a.in.at(x, y, c); },
      [&](int x, int y, const float *acc) {
        float *o = a.out.at(x, y);
        for (int co = 0; co < a.weights->cout; ++co)
          o[co] = acc[co];
        for (int co = a.weights->cout; co < a.out.pixel_stride; ++co)
          o[co] = 0.0f;
      });
}

} // namespace reference

const PfadnLayerKernels &pfadn_layers_reference() {
  static const PfadnLayerKernels k{"reference",
                                   reference::conv2d,
                                   reference::mosaic_conv,
                                   reference::transposed_conv,
                                   reference::upsample_bilinear,
                                   reference::conv2d_planar,
                                   reference::conv2d_hwc_to_planar,
                                   reference::conv2d_planar_to_hwc};
  return k;
}

} // namespace polar::kernels

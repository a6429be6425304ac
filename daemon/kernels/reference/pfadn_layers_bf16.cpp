#include "kernels/reference/pfadn_layers_bf16.h"

#include <algorithm>

#include "kernels/pfadn_layers_bf16.h"
#include "kernels/reference/pfadn_layers.h"

namespace polar::kernels {

namespace reference_bf16 {

namespace {
// Accumulators for the widest output of any layer (64 channels), on the stack, as the
// fp32 reference.
constexpr int kMaxChannels = 64;
} // namespace

void conv2d(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  if (!bf16_conv2d_covers(a) || w.cout > kMaxChannels) {
    reference::conv2d(a);
    return;
  }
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
            const float v = round_to_bf16(in[ci]);
            for (int co = 0; co < w.cout; ++co)
              acc[co] += v * round_to_bf16(k[co]);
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
  if (!bf16_mosaic_conv_covers(a) || a.weights[0]->cout > kMaxChannels) {
    reference::mosaic_conv(a);
    return;
  }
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
            const float v = round_to_bf16(in[ci]);
            for (int co = 0; co < w.cout; ++co)
              acc[co] += v * round_to_bf16(k[co]);
          }
        }
      float *out = a.out_parity[p] + std::ptrdiff_t(y >> 1) * a.out_cell_row_stride +
                   std::ptrdiff_t(x >> 1) * a.out_cell_pixel_stride;
      for (int co = 0; co < w.cout; ++co)
        out[co] = std::max(acc[co], 0.0f);
    }
}

} // namespace reference_bf16

const PfadnLayerKernels &pfadn_layers_reference_bf16() {
  static const PfadnLayerKernels k = [] {
    PfadnLayerKernels t = pfadn_layers_reference();
    t.name = "reference-bf16";
    t.conv2d = reference_bf16::conv2d;
    t.mosaic_conv = reference_bf16::mosaic_conv;
    return t;
  }();
  return k;
}

} // namespace polar::kernels

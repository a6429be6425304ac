#pragma once
// The PFADN layer kernels: the interface every heavy layer of a tile goes through, and
// the tables of each SIMD tier. The engine (demosaic/pfadn/tile_forward.h) does the
// planning, border rules, zero regions and the cheap per-pixel finishing around them.
// The scalar reference (kernels/reference/pfadn_layers.h) is the oracle that every
// optimised tier must match (within 1e-5 relative) on awkward shapes
// (tests/unit/kernels/pfadn_layers_test.cpp). The optimised tiers are one source,
// kernels/pfadn_layers_simd.inc, compiled per tier with that tier's flags
// (kernels/{generic,avx2,avx512}/pfadn_layers.cpp); kernels/kernel_set.h picks one.
//
// Data layout (decided here, relied on by every kernel):
//  - Feature maps are HWC: element (x, y, c) of a view lives at
//      data[y * row_stride + x * pixel_stride + c],
//    all strides in floats. The engine allocates every tensor with
//      pixel_stride = round_up(channels, kChannelAlign)   (8 floats = one AVX2 register)
//    except the 1-channel mosaic and intensity planes (pixel_stride 1) and the 2-channel
//    u,v map (pixel_stride 2); rows are contiguous (row_stride = width * pixel_stride) and
//    every buffer starts 64-byte aligned, so a pixel's channel vector starts 32-byte
//    aligned when pixel_stride is a multiple of 8. Channels in [channels, pixel_stride)
//    are padding: kernels write them as 0 and must not rely on reading them.
//  - Weights are packed once per model (ConvWeights): kernel[((ky*kw + kx)*cin + ci)*
//    co_stride + co] (Keras HWIO with the output channel padded to co_stride =
//    round_up(cout, kChannelAlign) with zeros), bias[co_stride]. A tier that wants
//    another packing derives it from this one in its own prepare step.
//  - Kernels never read outside the input window they are given and never allocate;
//    they run concurrently on different tiles with different views.
#include <cstddef>

namespace polar::kernels {

inline constexpr int kChannelAlign = 8;
inline constexpr int round_up_channels(int c) { return (c + kChannelAlign - 1) / kChannelAlign * kChannelAlign; }

struct TensorView {
  float *data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  int pixel_stride = 0;
  std::ptrdiff_t row_stride = 0;
  float *at(int x, int y) const { return data + std::ptrdiff_t(y) * row_stride + std::ptrdiff_t(x) * pixel_stride; }
};

struct ConstTensorView {
  const float *data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  int pixel_stride = 0;
  std::ptrdiff_t row_stride = 0;
  ConstTensorView() = default;
  ConstTensorView(const TensorView &v) // NOLINT: implicit by design
      : data(v.data), width(v.width), height(v.height), channels(v.channels), pixel_stride(v.pixel_stride),
        row_stride(v.row_stride) {}
  const float *at(int x, int y) const {
    return data + std::ptrdiff_t(y) * row_stride + std::ptrdiff_t(x) * pixel_stride;
  }
};

struct ConvWeights {
  const float *kernel = nullptr; // [kh][kw][cin][co_stride]
  const float *bias = nullptr;   // [co_stride]
  int kh = 0;
  int kw = 0;
  int cin = 0;
  int cout = 0;
  int co_stride = 0;
};

// Plain convolution, 'valid' over the given window (the engine has already put the
// zeros of Keras' 'same' padding into the window):
//   out(x, y, co) = act(bias[co] + sum_{ky, kx, ci} in(x + kx, y + ky, ci) * k[ky][kx][ci][co])
// for x < out.width, y < out.height; `in` is (out.width + kw - 1) x (out.height + kh - 1).
// act = ReLU when relu, identity otherwise. Used for the 1x1 and 3x3 convs at quarter
// resolution and for the two 5x5 heads at full resolution (merged into one conv with
// cout = 2: channel 0 = u, 1 = v).
struct Conv2dArgs {
  ConstTensorView in;
  TensorView out;
  const ConvWeights *weights = nullptr;
  bool relu = true;
};

// One mosaiced-conv block (four 2x2 convolutions, one per pixel parity), then ReLU:
//   out(x, y, co) = relu(bias_p[co] + sum_{dy, dx in {0,1}, ci} in(x + dx, y + dy, ci) * k_p[dy][dx][ci][co])
// with p = 2 * (y & 1) + (x & 1) (the window origin is at even image coordinates, so
// local parity is image parity), for x < width, y < height; `in` is (width+1) x
// (height+1). This equals the authors' Keras block — crop r rows and c columns,
// convolve 2x2 stride 2, upsample nearest, zero-pad back, mask to parity (r, c), sum —
// everywhere except the last row/column of the image, which the engine fills afterwards
// (demosaic/pfadn/tile_forward.cpp, border_rule_full and border_rule_cube).
//
// The output is addressed per parity so that the same kernel can write a full-
// resolution HWC map (block 0) or the parity-stacked quarter-resolution cube (block 1,
// stacking fused into the store): output pixel (x, y) with parity p is stored at
//   out_parity[p] + (y >> 1) * out_cell_row_stride + (x >> 1) * out_cell_pixel_stride + co.
struct MosaicConvArgs {
  ConstTensorView in;
  int width = 0;
  int height = 0;
  const ConvWeights *weights[4] = {}; // by parity p; kh = kw = 2
  float *out_parity[4] = {};
  std::ptrdiff_t out_cell_row_stride = 0;
  int out_cell_pixel_stride = 0;
};

// The 5x5 stride-2 transposed conv to one output channel, TensorFlow semantics with
// 'same' padding: the full transposed conv of n input cells has 2n + 3 outputs, of
// which 'same' keeps 2n, cropping ONE before and TWO after (asymmetric). The kernel is
// applied unflipped (the transposed conv is the gradient of a correlation):
//   full(2 i + k) += in(i) * w[k]  (per axis),  out(o) = full(o + 1) + bias.
// In window terms: `in` starts one cell before the output's first cell and holds
// (out.width / 2 + 2) x (out.height / 2 + 2) cells (zeros outside the image); local
// output pixel (x, y) sums in(tx, ty) * w[ky][kx] over the taps with
//   kx = x + 3 - 2 tx in [0, 5),  ky = y + 3 - 2 ty in [0, 5)
// (even x: 2 taps per axis, odd x: 3). Weights: kernel[(ky*5 + kx)*cin + ci] (Keras
// [5,5,1,cin]), bias[0]. out.width and out.height are even.
struct TransposedConvArgs {
  ConstTensorView in;
  TensorView out; // 1 channel
  const float *kernel = nullptr;
  float bias = 0.0f;
};

// Bilinear upsampling x2 of `in` into `out` through per-column and per-row tap tables
// (built by the engine, which knows the image border):
//   out(x, y, c) = lerp_y(lerp_x(in(x0[x], y0[y]), in(x1[x], y0[y]), fx[x]),
//                         lerp_x(in(x0[x], y1[y]), in(x1[x], y1[y]), fx[x]), fy[y])
// with lerp_t(a, b, f) = a + (b - a) * f.
struct UpsampleArgs {
  ConstTensorView in;
  TensorView out;
  const int *x0 = nullptr;
  const int *x1 = nullptr;
  const float *fx = nullptr;
  const int *y0 = nullptr;
  const int *y1 = nullptr;
  const float *fy = nullptr;
};

// ---- planar feature maps (pixels across the vector lanes) -------------------------------
//
// The 12- and 8-channel maps waste a quarter (half) of a 16-float vector when their
// channels run across it, so they are stored PLANAR: element (x, y, c) of a view lives at
//   data[c * plane_stride + y * row_stride + x]
// (floats). The engine allocates rows of round_up(width, kPlanarRowAlign) floats, every
// buffer 64-byte aligned; floats past a row's width are padding that kernels neither
// read nor write. The planar kernels vectorise over the pixels of a row and keep a block
// of output channels x pixel vectors in registers, so an input vector is loaded once per
// (tap, input channel) and used by every output channel of the block, each weight a
// broadcast scalar of the ConvWeights packing above (which they read unchanged).
inline constexpr int kPlanarRowAlign = 16;
inline constexpr int round_up_row(int width) { return (width + kPlanarRowAlign - 1) / kPlanarRowAlign * kPlanarRowAlign; }

struct PlanarView {
  float *data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  std::ptrdiff_t row_stride = 0;
  std::ptrdiff_t plane_stride = 0;
  float *at(int x, int y, int c = 0) const {
    return data + std::ptrdiff_t(c) * plane_stride + std::ptrdiff_t(y) * row_stride + x;
  }
};

struct ConstPlanarView {
  const float *data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  std::ptrdiff_t row_stride = 0;
  std::ptrdiff_t plane_stride = 0;
  ConstPlanarView() = default;
  ConstPlanarView(const PlanarView &v) // NOLINT: implicit by design
      : data(v.data), width(v.width), height(v.height), channels(v.channels), row_stride(v.row_stride),
        plane_stride(v.plane_stride) {}
  const float *at(int x, int y, int c = 0) const {
    return data + std::ptrdiff_t(c) * plane_stride + std::ptrdiff_t(y) * row_stride + x;
  }
};

// The conv of Conv2dArgs (same formula, same 'valid' window rule, any kh x kw) between
// layouts: planar -> planar (the 3x3 12->12 maps), HWC -> planar (the merged 1x1 64->24
// int.shrink + ang.reduce reading the parity cube) and planar -> HWC (the 1x1 12->64
// int.expand feeding the transposed conv, the 3x3 12->8 ang.conv2 feeding the bilinear
// x2). Planar outputs get exactly weights->cout planes; HWC outputs follow Conv2dArgs
// (padding lanes written as 0). ConvWeights as above (co_stride = round_up_channels(cout)).
struct PlanarConvArgs {
  ConstPlanarView in;
  PlanarView out;
  const ConvWeights *weights = nullptr;
  bool relu = true;
};
struct HwcToPlanarConvArgs {
  ConstTensorView in;
  PlanarView out;
  const ConvWeights *weights = nullptr;
  bool relu = true;
};
struct PlanarToHwcConvArgs {
  ConstPlanarView in;
  TensorView out;
  const ConvWeights *weights = nullptr;
  bool relu = true;
};

struct PfadnLayerKernels {
  const char *name; // "reference", "generic", "avx2", "avx512" (or a bench's wrapper)
  void (*conv2d)(const Conv2dArgs &);
  void (*mosaic_conv)(const MosaicConvArgs &);
  void (*transposed_conv)(const TransposedConvArgs &);
  void (*upsample_bilinear)(const UpsampleArgs &);
  // The planar entries (above); every table fills them (the engine calls them).
  void (*conv2d_planar)(const PlanarConvArgs &);
  void (*conv2d_hwc_to_planar)(const HwcToPlanarConvArgs &);
  void (*conv2d_planar_to_hwc)(const PlanarToHwcConvArgs &);
};

// Per-tier tables; nullptr where the tier was not compiled into this build. A non-null
// table may still need instructions this CPU lacks: kernels/kernel_set.h checks that.
const PfadnLayerKernels *pfadn_layers_generic();
const PfadnLayerKernels *pfadn_layers_avx2();
const PfadnLayerKernels *pfadn_layers_avx512();

} // namespace polar::kernels

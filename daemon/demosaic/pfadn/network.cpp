#include "demosaic/pfadn/network.h"

#include <array>

namespace polar::pfadn {

namespace {
constexpr int F = kFeatureChannels;
constexpr std::array<LayerSpec, kLayerCount> kLayers = {{
    {"mconv0.r0c0", LayerKind::MosaicConv, 2, 1, F, true, "mosaiced conv block 0, parity (row 0, col 0)"},
    {"mconv0.r0c1", LayerKind::MosaicConv, 2, 1, F, true, "mosaiced conv block 0, parity (row 0, col 1)"},
    {"mconv0.r1c0", LayerKind::MosaicConv, 2, 1, F, true, "mosaiced conv block 0, parity (row 1, col 0)"},
    {"mconv0.r1c1", LayerKind::MosaicConv, 2, 1, F, true, "mosaiced conv block 0, parity (row 1, col 1)"},
    {"mconv1.r0c0", LayerKind::MosaicConv, 2, F, F, true, "mosaiced conv block 1, parity (row 0, col 0)"},
    {"mconv1.r0c1", LayerKind::MosaicConv, 2, F, F, true, "mosaiced conv block 1, parity (row 0, col 1)"},
    {"mconv1.r1c0", LayerKind::MosaicConv, 2, F, F, true, "mosaiced conv block 1, parity (row 1, col 0)"},
    {"mconv1.r1c1", LayerKind::MosaicConv, 2, F, F, true, "mosaiced conv block 1, parity (row 1, col 1)"},
    {"int.shrink", LayerKind::Conv2d, 1, kCubeChannels, 12, true, "intensity: shrink 1x1"},
    {"int.map1", LayerKind::Conv2d, 3, 12, 12, true, "intensity: mapping 3x3 (1 of 4)"},
    {"int.map2", LayerKind::Conv2d, 3, 12, 12, true, "intensity: mapping 3x3 (2 of 4)"},
    {"int.map3", LayerKind::Conv2d, 3, 12, 12, true, "intensity: mapping 3x3 (3 of 4)"},
    {"int.map4", LayerKind::Conv2d, 3, 12, 12, true, "intensity: mapping 3x3 (4 of 4)"},
    {"int.expand", LayerKind::Conv2d, 1, 12, kCubeChannels, true, "intensity: expand 1x1"},
    {"int.deconv", LayerKind::TransposedConv2d, 5, kCubeChannels, 1, false,
     "intensity: 5x5 stride-2 transposed conv to full resolution"},
    {"ang.reduce", LayerKind::Conv2d, 1, kCubeChannels, 12, true, "angle: reduce 1x1"},
    {"ang.conv1", LayerKind::Conv2d, 3, 12, 12, true, "angle: 3x3"},
    {"ang.conv2", LayerKind::Conv2d, 3, 12, 8, true, "angle: 3x3 (then bilinear x2)"},
    {"ang.head_u", LayerKind::Conv2d, 5, 8, 1, false, "angle: 5x5 head u (full resolution)"},
    {"ang.head_v", LayerKind::Conv2d, 5, 8, 1, false, "angle: 5x5 head v (full resolution)"},
}};
} // namespace

std::span<const LayerSpec> layers() { return kLayers; }

LayerIndex mosaic_conv_layer(int block, int r, int c) {
  return LayerIndex(kMconv0R0C0 + 4 * block + 2 * r + c);
}

std::string kernel_name(const LayerSpec &l) { return std::string(l.name) + ".kernel"; }
std::string bias_name(const LayerSpec &l) { return std::string(l.name) + ".bias"; }

std::vector<int> kernel_shape(const LayerSpec &l) {
  if (l.kind == LayerKind::TransposedConv2d) // Keras stores [kh, kw, out, in]
    return {l.kernel, l.kernel, l.out_channels, l.in_channels};
  return {l.kernel, l.kernel, l.in_channels, l.out_channels};
}

const std::vector<TensorSpec> &expected_tensors() {
  static const std::vector<TensorSpec> specs = [] {
    std::vector<TensorSpec> out;
    for (const LayerSpec &l : kLayers) {
      out.push_back({kernel_name(l), kernel_shape(l)});
      out.push_back({bias_name(l), {l.out_channels}});
    }
    return out;
  }();
  return specs;
}

double macs_per_pixel() {
  double macs = 0;
  for (const LayerSpec &l : kLayers) {
    const double taps = double(l.kernel) * l.kernel * l.in_channels * l.out_channels;
    switch (l.kind) {
    case LayerKind::MosaicConv: // runs on the quarter of the pixels that have its parity
      macs += taps / 4.0;
      break;
    case LayerKind::Conv2d: // quarter resolution except the two full-resolution heads
      macs += (l.kernel == 5 ? 1.0 : 0.25) * taps;
      break;
    case LayerKind::TransposedConv2d: // each output pixel sums taps/4 of the 25 kernel taps
      macs += taps / 4.0;
      break;
    }
  }
  return macs;
}

} // namespace polar::pfadn

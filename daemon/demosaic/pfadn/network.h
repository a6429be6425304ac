#pragma once
// The PFADN graph as its authors released it (Pistellato et al., "Deep Demosaicing for
// Polarimetric Filter Array Cameras", IEEE TIP 31, 2022; weights DAISCVprojects/PFADN):
//
//   mosaic (1 ch, full resolution, IMX250MZR sensor phase 90 45 / 135 0)
//   -> mosaiced-conv block 0 (1 -> 16) -> mosaiced-conv block 1 (16 -> 16)
//   -> parity stacking into a quarter-resolution cube of 64 channels
//   -> intensity branch: 1x1 (12) -> 4x 3x3 (12) -> 1x1 (64) -> 5x5 stride-2 transposed
//      conv (1)                                   = raw intensity, full resolution
//   -> angle branch: 1x1 (12) -> 3x3 (12) -> 3x3 (8) -> bilinear x2 -> 5x5 heads u, v
//      -> (u, v) / |(u, v)|                       = doubled-angle unit vector
//
// ReLU follows every convolution except the transposed conv and the two heads. The
// paper describes three mosaiced-conv blocks; the released weights have two. The exact
// Keras semantics of each layer (borders included) are documented where each layer is
// implemented (kernels/reference/pfadn_layers.h, kernels/pfadn_layers.h, tile_forward.h).
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace polar::pfadn {

inline constexpr std::string_view kArchitectureId = "pfadn";
inline constexpr unsigned kArchitectureVersion = 1; // two mosaiced-conv blocks

inline constexpr int kMosaicConvBlocks = 2;
inline constexpr int kFeatureChannels = 16;                // each mosaiced-conv block
inline constexpr int kCubeChannels = 4 * kFeatureChannels; // parity-stacked cube

enum class LayerKind {
  MosaicConv,      // one of the four 2x2 stride-2 convolutions of a mosaiced-conv block
  Conv2d,          // 'same' zero padding, stride 1
  TransposedConv2d // 5x5, stride 2, TensorFlow 'same' padding
};

struct LayerSpec {
  std::string_view name; // tensor names are name + ".kernel" and name + ".bias"
  LayerKind kind;
  int kernel;       // square kernel edge
  int in_channels;
  int out_channels;
  bool relu;
  std::string_view role; // one line for `polarctl model info`
};

// Layer names, in the order the graph runs them. The mosaiced-conv layers are called
// "mconv<block>.r<R>c<C>": the convolution that crops R rows and C columns, whose output
// lands on the pixels at row parity R and column parity C.
enum LayerIndex : int {
  kMconv0R0C0, kMconv0R0C1, kMconv0R1C0, kMconv0R1C1,
  kMconv1R0C0, kMconv1R0C1, kMconv1R1C0, kMconv1R1C1,
  kIntShrink, kIntMap1, kIntMap2, kIntMap3, kIntMap4, kIntExpand, kIntDeconv,
  kAngReduce, kAngConv1, kAngConv2, kAngHeadU, kAngHeadV,
  kLayerCount
};

std::span<const LayerSpec> layers();
inline const LayerSpec &layer(LayerIndex i) { return layers()[std::size_t(i)]; }
// The mosaiced-conv layer of `block` whose output lands on row parity r, column parity c.
LayerIndex mosaic_conv_layer(int block, int r, int c);

struct TensorSpec {
  std::string name;
  std::vector<int> shape; // Keras layout (see proto/polar/v1/model.proto)
};
// Every tensor a model file of this architecture must hold, kernels then biases per layer.
const std::vector<TensorSpec> &expected_tensors();
std::string kernel_name(const LayerSpec &l);
std::string bias_name(const LayerSpec &l);
std::vector<int> kernel_shape(const LayerSpec &l);

// Multiply-accumulates per full-resolution output pixel (exact for the whole network
// up to the border rows): used by benchmarks to report GFLOP/s.
double macs_per_pixel();

// How far the outputs at pixel (x, y) look into the mosaic, from the layer geometry:
// intensity uses rows/columns [-kIntensityReachBefore, +kIntensityReachAfter], the
// angle vector [-kAngleReachBefore, +kAngleReachAfter] (these agree with the
// receptive field measured on the authors' network: -11..+12 and -8..+10).
inline constexpr int kIntensityReachBefore = 11;
inline constexpr int kIntensityReachAfter = 12;
inline constexpr int kAngleReachBefore = 8;
inline constexpr int kAngleReachAfter = 10;

} // namespace polar::pfadn

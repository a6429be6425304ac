#pragma once
// Seam-free tiling of the PFADN network.
//
// A tile is an even-aligned rectangle of output pixels. For it, plan_tile() works back
// through the graph, layer by layer and separately per axis, to the window of every
// intermediate tensor that the tile's outputs depend on, clipped to the image: the
// halo is made of real neighbour pixels, never of padding. Every value a tile computes
// is therefore computed exactly as whole-image inference computes it, and the stitched
// result equals whole-image inference (bit for bit with the reference kernels).
//
// Keras semantics reproduced at the IMAGE border (and only there; a tile edge inside
// the image is no border at all):
//  - Zero 'same' padding of the 1x1/3x3/5x5 convolutions: window parts outside the
//    image are filled with zeros before the next layer reads them.
//  - Mosaiced-conv blocks: MConv(r, c) crops r rows / c columns, convolves 2x2 stride
//    2, upsamples nearest, zero-pads back to full size and duplicates the second-to-last
//    row/column into the last one, then masks to parity (r, c). Inside the image that is
//    a stride-1 2x2 conv anchored at the pixel (kernels.h); the last row/column (odd
//    parity) instead repeats the value of the same-parity pixel two rows/columns back:
//    out(H-1, x) = out(H-3, x), out(y, W-1) = out(y, W-3) (tiling.cpp, border_rule_*).
//  - The stride-2 transposed conv (TensorFlow 'same': one output row/column cropped
//    before, two after): input cells outside the image contribute nothing (zeros).
//  - Bilinear x2 (Keras UpSampling2D(interpolation='bilinear'), TF2 resize with
//    half-pixel centres): output o samples input coordinate o/2 - 1/4, i.e. even
//    o = 2m: 0.25 x[m-1] + 0.75 x[m], odd o = 2m+1: 0.75 x[m] + 0.25 x[m+1], with the
//    neighbour index clamped to the image (so the first and last rows copy x[0], x[N-1]).
//  - DoLP (not a network output; as the authors compute it): quarter-resolution Stokes
//    of the raw mosaic, DoLP = |(S1, S2)| / S0 with the least-squares S0 = (I0 + I45 +
//    I90 + I135) / 2, upsampled x2 with OpenCV's INTER_CUBIC (Keys a = -0.75, half-pixel
//    centres, border replicated), clamped to [0, 1].
#include <array>
#include <cstddef>
#include <vector>

#include "core/image.h"
#include "core/mosaic_phase.h"
#include "demosaic/pfadn/kernels.h"
#include "demosaic/pfadn/model.h"

namespace polar::pfadn {

// Half-open interval [begin, end) along one axis.
struct Span {
  int begin = 0;
  int end = 0;
  int size() const { return end > begin ? end - begin : 0; }
  friend bool operator==(const Span &, const Span &) = default;
};

// The tensors of one tile; "cells" are quarter-resolution (2x2 pixel) positions.
enum TileTensor : int {
  kMosaicIn,  // full res, the network input (a view of the frame)
  kBlock0,    // full res, 16 ch: mosaiced-conv block 0
  kCube,      // cells, 64 ch: mosaiced-conv block 1, parity-stacked
  kInt1, kInt2, kInt3, kInt4, kInt5, // cells, 12 ch: int.shrink, int.map1..4
  kInt6,      // cells, 64 ch: int.expand (transposed-conv input)
  kAng1, kAng2, // cells, 12 ch: ang.reduce, ang.conv1
  kAng3,      // cells, 8 ch: ang.conv2
  kAngUp,     // full res, 8 ch: bilinear x2 of kAng3 (heads input)
  kUV,        // full res, 2 ch: the u and v heads (the tile's output pixels)
  kIntensity, // full res, 1 ch: raw intensity (the tile's output pixels)
  kDolpCells, // cells: quarter-resolution DoLP for the bicubic upsampling
  kTileTensorCount
};

// For each tensor along one axis: `window`, the span held in scratch memory, and
// `computed`, the part inside the image that a kernel computes (window parts outside
// it are zeros). Only the mosaiced-conv tensors differ: their last image row/column
// comes from the border rule, not from the kernel.
struct AxisPlan {
  std::array<Span, kTileTensorCount> window;
  std::array<Span, kTileTensorCount> computed;
  bool at_end = false; // the windows reach the image's last row/column (border rule applies)
};

// image_length: even, >= 4; output: even-aligned span inside it.
AxisPlan plan_axis(Span output, int image_length);

struct TilePlan {
  AxisPlan x;
  AxisPlan y;
};

// Even-aligned tiles covering a width x height image, at most tile_width x tile_height
// each, sizes balanced so that no thin sliver tile is left at the end.
std::vector<std::array<Span, 2>> make_tile_grid(int width, int height, int tile_width, int tile_height);

// Weights repacked once per model into the layout of kernels.h.
class PreparedWeights {
public:
  explicit PreparedWeights(const Model &model); // model must be valid
  const ConvWeights &mosaic(int block, int parity) const { return mconv_[std::size_t(block * 4 + parity)]; }
  const ConvWeights &conv(int layer_index) const { return conv_[std::size_t(layer_index)]; }
  const ConvWeights &heads() const { return heads_; } // u (channel 0) and v (channel 1)
  const float *deconv_kernel() const { return deconv_kernel_.data(); }
  float deconv_bias() const { return deconv_bias_; }

private:
  ConvWeights pack(const Model &model, int layer_index, std::vector<float> &kernel, std::vector<float> &bias);
  std::array<ConvWeights, 8> mconv_{};
  std::array<ConvWeights, 32> conv_{};
  ConvWeights heads_{};
  std::vector<std::vector<float>> storage_;
  std::vector<float> deconv_kernel_;
  float deconv_bias_ = 0.0f;
};

// Where a tile writes: full-image planes (any may be null), in the coordinates of the
// network's input image shifted by (-offset_x, -offset_y); pixels that land outside
// [0, width) x [0, height) are not written (the one-pixel pad of a phase shift).
struct TileOutputs {
  float *s0 = nullptr, *s1 = nullptr, *s2 = nullptr, *aolp = nullptr, *dolp = nullptr;
  float *raw_intensity = nullptr, *raw_u = nullptr, *raw_v = nullptr;
  int width = 0;
  int height = 0;
  int offset_x = 0;
  int offset_y = 0;
};

// Scratch memory of one worker: every tensor of a tile, allocated once for the largest
// tile (reserve) and reused; run_tile() allocates nothing when the tile fits.
class TileScratch {
public:
  void reserve(const TilePlan &largest);
  float *buffer(TileTensor t, std::size_t floats);
  std::vector<int> &table_int(int i) { return tables_int_[std::size_t(i)]; }
  std::vector<float> &table_float(int i) { return tables_float_[std::size_t(i)]; }
  std::size_t bytes() const;

private:
  std::array<ImageF, kTileTensorCount> buffers_;
  std::array<std::vector<int>, 4> tables_int_;
  std::array<std::vector<float>, 2> tables_float_;
};

// The fixed parameters of running tiles of one model.
struct TileContext {
  const Model *model = nullptr;
  const PreparedWeights *weights = nullptr;
  const Kernels *kernels = nullptr;
};

// Computes one tile of `mosaic` (already in the model's mosaic phase) into `outputs`.
void run_tile(const TileContext &context, const ImageF &mosaic, const std::array<Span, 2> &tile,
              TileScratch &scratch, const TileOutputs &outputs);

// Pixel-stride choice of kernels.h for each tile tensor.
int tensor_channels(TileTensor t);
int tensor_pixel_stride(TileTensor t);

} // namespace polar::pfadn

#pragma once
// The forward pass of the PFADN network over one tile: the layer kernels
// (kernels/pfadn_layers.h) run over the windows of the tile's plan (tile_plan.h) in
// scratch memory (tile_scratch.h), then the per-pixel finish writes the frame planes.
//
// Keras semantics reproduced at the IMAGE border (and only there; a tile edge inside
// the image is no border at all):
//  - Zero 'same' padding of the 1x1/3x3/5x5 convolutions: window parts outside the
//    image are filled with zeros before the next layer reads them.
//  - Mosaiced-conv blocks: MConv(r, c) crops r rows / c columns, convolves 2x2 stride
//    2, upsamples nearest, zero-pads back to full size and duplicates the second-to-last
//    row/column into the last one, then masks to parity (r, c). Inside the image that is
//    a stride-1 2x2 conv anchored at the pixel (kernels/pfadn_layers.h); the last
//    row/column (odd parity) instead repeats the value of the same-parity pixel two
//    rows/columns back: out(H-1, x) = out(H-3, x), out(y, W-1) = out(y, W-3)
//    (tile_forward.cpp, border_rule_*).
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

#include "core/image.h"
#include "demosaic/pfadn/model.h"
#include "demosaic/pfadn/prepared_weights.h"
#include "demosaic/pfadn/tile_plan.h"
#include "demosaic/pfadn/tile_scratch.h"
#include "kernels/pfadn_layers.h"
#include "kernels/polar_math.h"

namespace polar::pfadn {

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

// The fixed parameters of running tiles of one model.
struct TileContext {
  const Model *model = nullptr;
  const PreparedWeights *weights = nullptr;
  const kernels::PfadnLayerKernels *layers = nullptr;
  const kernels::PolarMathKernels *polar_math = nullptr; // the AoLP of the per-pixel finish
};

// Computes one tile of `mosaic` (already in the model's mosaic phase) into `outputs`.
void run_tile(const TileContext &context, const ImageF &mosaic, const std::array<Span, 2> &tile,
              TileScratch &scratch, const TileOutputs &outputs);

} // namespace polar::pfadn

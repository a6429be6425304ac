#pragma once
// The work of a tile after its last layer (tile_forward.h): DoLP as the authors compute
// it (quarter-resolution Stokes of the raw mosaic, OpenCV INTER_CUBIC x2, clamped), and
// the per-pixel finish that turns the network's raw intensity and (u, v) into the frame
// planes (S0, S1, S2, AoLP, DoLP and the raw outputs).
#include "core/image.h"
#include "demosaic/pfadn/model.h"
#include "demosaic/pfadn/tile_forward.h"
#include "demosaic/pfadn/tile_plan.h"
#include "kernels/pfadn_layers.h"

namespace polar::pfadn {

// DoLP over the tile's output window (plan window kIntensity) into `dolp_out` (row stride
// out_stride floats); cells_scratch holds the kDolpCells tensor's floats (tile_scratch.h).
void compute_dolp(const Model &model, const ImageF &mosaic, const TilePlan &plan, float *cells_scratch,
                  float *dolp_out, int out_stride);

// Writes the tile's output pixels into the frame planes: `intensity` and `uv` are the
// kIntensity and kUV tensors, `dolp` what compute_dolp() wrote (row stride = the
// output window's width).
void finish_tile(const TileContext &context, const TilePlan &plan, const kernels::ConstTensorView &intensity,
                 const kernels::ConstTensorView &uv, const float *dolp, const TileOutputs &outputs);

} // namespace polar::pfadn

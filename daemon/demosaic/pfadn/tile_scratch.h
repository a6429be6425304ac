#pragma once
// Scratch memory of the tile forward pass: every tensor of a tile, with the channel
// count the network description gives it and the pixel stride of the kernels' data
// layout (kernels/pfadn_layers.h).
#include <array>
#include <cstddef>
#include <vector>

#include "core/image.h"
#include "demosaic/pfadn/tile_plan.h"

namespace polar::pfadn {

// Channels of each tile tensor: out_channels of the layer that produces it (network.h);
// the network input, the intensity and the DoLP cells have one.
int tensor_channels(TileTensor t);
// Pixel-stride choice of kernels/pfadn_layers.h for each tile tensor held HWC.
int tensor_pixel_stride(TileTensor t);
// The 12-channel maps of both branches (kInt1..kInt5, kAng1, kAng2) are planar
// (kernels/pfadn_layers.h, PlanarView: pixels across the vector lanes); the rest is HWC.
bool tensor_is_planar(TileTensor t);
// Planes a planar tensor's buffer holds: kInt1 holds 24, int.shrink's 12 and then
// ang.reduce's 12 (the two 1x1 convs on the cube run as one 64 -> 24 conv over kInt1's
// window, which contains kAng1's: tile_plan.cpp grows kInt1 one cell more), so kAng1
// has no buffer of its own (0) and is a view into kInt1's.
int tensor_planes(TileTensor t);
// Floats tensor t of a tile with this plan needs in scratch.
std::size_t tensor_floats(TileTensor t, const TilePlan &plan);

// Scratch memory of one worker: every tensor of a tile, allocated once for the largest
// tile (reserve) and reused; run_tile() (tile_forward.h) allocates nothing when the
// tile fits.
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

} // namespace polar::pfadn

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
// Pixel-stride choice of kernels/pfadn_layers.h for each tile tensor.
int tensor_pixel_stride(TileTensor t);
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

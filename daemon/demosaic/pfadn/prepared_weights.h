#pragma once
// The weights of one model repacked once into the layout of the layer kernels
// (kernels/pfadn_layers.h: [ky][kx][ci][co_stride], output channels padded with zeros),
// shared read-only by every tile of every frame.
#include <array>
#include <cstddef>
#include <vector>

#include "demosaic/pfadn/model.h"
#include "kernels/pfadn_layers.h"

namespace polar::pfadn {

class PreparedWeights {
public:
  explicit PreparedWeights(const Model &model); // model must be valid
  const kernels::ConvWeights &mosaic(int block, int parity) const { return mconv_[std::size_t(block * 4 + parity)]; }
  const kernels::ConvWeights &conv(int layer_index) const { return conv_[std::size_t(layer_index)]; }
  const kernels::ConvWeights &heads() const { return heads_; } // u (channel 0) and v (channel 1)
  // int.shrink and ang.reduce (both 1x1 64 -> 12 on the parity cube) as one 64 -> 24
  // conv: output channels 0..11 int.shrink, 12..23 ang.reduce (one pass over the cube).
  const kernels::ConvWeights &cube_reduce() const { return cube_reduce_; }
  const float *deconv_kernel() const { return deconv_kernel_.data(); }
  float deconv_bias() const { return deconv_bias_; }

private:
  kernels::ConvWeights pack(const Model &model, int layer_index, std::vector<float> &kernel, std::vector<float> &bias);
  std::array<kernels::ConvWeights, 8> mconv_{};
  std::array<kernels::ConvWeights, 32> conv_{};
  kernels::ConvWeights heads_{};
  kernels::ConvWeights cube_reduce_{};
  std::vector<std::vector<float>> storage_;
  std::vector<float> deconv_kernel_;
  float deconv_bias_ = 0.0f;
};

} // namespace polar::pfadn

#include "demosaic/pfadn/tile_scratch.h"

#include "demosaic/pfadn/network.h"
#include "kernels/pfadn_layers.h"

namespace polar::pfadn {

int tensor_channels(TileTensor t) {
  auto out = [](LayerIndex l) { return layer(l).out_channels; };
  switch (t) {
  case kMosaicIn: return layer(kMconv0R0C0).in_channels;
  case kBlock0: return out(kMconv0R0C0);
  case kCube: return 4 * out(kMconv1R0C0); // the four parities stacked
  case kInt1: return out(kIntShrink);
  case kInt2: return out(kIntMap1);
  case kInt3: return out(kIntMap2);
  case kInt4: return out(kIntMap3);
  case kInt5: return out(kIntMap4);
  case kInt6: return out(kIntExpand);
  case kAng1: return out(kAngReduce);
  case kAng2: return out(kAngConv1);
  case kAng3: return out(kAngConv2);
  case kAngUp: return out(kAngConv2); // bilinear x2 keeps the channels
  case kUV: return out(kAngHeadU) + out(kAngHeadV);
  case kIntensity: return out(kIntDeconv);
  case kDolpCells: return 1; // not a network tensor
  case kTileTensorCount: break;
  }
  return 0;
}

int tensor_pixel_stride(TileTensor t) {
  const int c = tensor_channels(t);
  return c <= 2 ? c : kernels::round_up_channels(c);
}

bool tensor_is_planar(TileTensor t) {
  switch (t) {
  case kInt1: case kInt2: case kInt3: case kInt4: case kInt5: case kAng1: case kAng2: return true;
  default: return false;
  }
}

int tensor_planes(TileTensor t) {
  if (t == kInt1)
    return tensor_channels(kInt1) + tensor_channels(kAng1);
  if (t == kAng1)
    return 0;
  return tensor_channels(t);
}

std::size_t tensor_floats(TileTensor t, const TilePlan &plan) {
  if (tensor_is_planar(t))
    return std::size_t(tensor_planes(t)) * plan.y.window[t].size() * kernels::round_up_row(plan.x.window[t].size());
  std::size_t n = std::size_t(plan.x.window[t].size()) * plan.y.window[t].size() * tensor_pixel_stride(t);
  if (t == kDolpCells) // plus the horizontally interpolated rows
    n += std::size_t(plan.y.window[t].size()) * plan.x.window[kIntensity].size();
  return n;
}

void TileScratch::reserve(const TilePlan &largest) {
  for (int t = 0; t < kTileTensorCount; ++t)
    if (t != kMosaicIn && tensor_floats(TileTensor(t), largest) > 0) // kMosaicIn: a view of the frame
      buffer(TileTensor(t), tensor_floats(TileTensor(t), largest));
  const std::size_t w = std::size_t(largest.x.window[kAngUp].size());
  const std::size_t h = std::size_t(largest.y.window[kAngUp].size());
  tables_int_[0].reserve(w);
  tables_int_[1].reserve(w);
  tables_int_[2].reserve(h);
  tables_int_[3].reserve(h);
  tables_float_[0].reserve(w);
  tables_float_[1].reserve(h);
}

float *TileScratch::buffer(TileTensor t, std::size_t floats) {
  ImageF &b = buffers_[std::size_t(t)];
  if (std::size_t(b.width()) < floats)
    b.resize(int(floats), 1);
  return b.data();
}

std::size_t TileScratch::bytes() const {
  std::size_t n = 0;
  for (const ImageF &b : buffers_)
    n += b.bytes();
  for (const auto &v : tables_int_)
    n += v.capacity() * sizeof(int);
  for (const auto &v : tables_float_)
    n += v.capacity() * sizeof(float);
  return n;
}

} // namespace polar::pfadn

#include "demosaic/pfadn/prepared_weights.h"

#include <algorithm>

#include "demosaic/pfadn/network.h"

namespace polar::pfadn {

kernels::ConvWeights PreparedWeights::pack(const Model &model, int layer_index, std::vector<float> &kernel,
                                  std::vector<float> &bias) {
  const LayerSpec &l = layers()[std::size_t(layer_index)];
  const Tensor &k = *model.find(kernel_name(l));
  const Tensor &b = *model.find(bias_name(l));
  kernels::ConvWeights w;
  w.kh = w.kw = l.kernel;
  w.cin = l.in_channels;
  w.cout = l.out_channels;
  w.co_stride = kernels::round_up_channels(w.cout);
  kernel.assign(std::size_t(w.kh) * w.kw * w.cin * w.co_stride, 0.0f);
  bias.assign(std::size_t(w.co_stride), 0.0f);
  for (int tap = 0; tap < w.kh * w.kw; ++tap)
    for (int ci = 0; ci < w.cin; ++ci)
      for (int co = 0; co < w.cout; ++co)
        kernel[(std::size_t(tap) * w.cin + ci) * w.co_stride + co] =
            k.data[(std::size_t(tap) * w.cin + ci) * w.cout + co];
  std::copy(b.data.begin(), b.data.end(), bias.begin());
  w.kernel = kernel.data();
  w.bias = bias.data();
  return w;
}

PreparedWeights::PreparedWeights(const Model &model) {
  storage_.reserve(2 * kLayerCount + 4);
  auto add = [&](int layer_index) {
    storage_.emplace_back();
    auto &k = storage_.back();
    storage_.emplace_back();
    auto &b = storage_.back();
    return pack(model, layer_index, k, b);
  };
  for (int block = 0; block < kMosaicConvBlocks; ++block)
    for (int p = 0; p < 4; ++p)
      mconv_[std::size_t(block * 4 + p)] = add(mosaic_conv_layer(block, p >> 1, p & 1));
  for (int i : {kIntShrink, kIntMap1, kIntMap2, kIntMap3, kIntMap4, kIntExpand, kAngReduce, kAngConv1, kAngConv2})
    conv_[std::size_t(i)] = add(i);

  // The two 5x5 heads as one conv with two output channels (u, v).
  const kernels::ConvWeights u = add(kAngHeadU);
  const kernels::ConvWeights v = add(kAngHeadV);
  heads_ = u;
  heads_.cout = 2;
  storage_.emplace_back(std::size_t(u.kh) * u.kw * u.cin * u.co_stride, 0.0f);
  float *k = storage_.back().data();
  for (std::size_t i = 0; i < std::size_t(u.kh) * u.kw * u.cin; ++i) {
    k[i * u.co_stride + 0] = u.kernel[i * u.co_stride];
    k[i * u.co_stride + 1] = v.kernel[i * v.co_stride];
  }
  storage_.emplace_back(std::size_t(u.co_stride), 0.0f);
  float *bias = storage_.back().data();
  bias[0] = u.bias[0];
  bias[1] = v.bias[0];
  heads_.kernel = k;
  heads_.bias = bias;

  // int.shrink and ang.reduce side by side: [ci][co_stride 24], bias [24].
  {
    const kernels::ConvWeights &a = conv_[std::size_t(kIntShrink)], &b = conv_[std::size_t(kAngReduce)];
    kernels::ConvWeights m = a;
    m.cout = a.cout + b.cout;
    m.co_stride = kernels::round_up_channels(m.cout);
    storage_.emplace_back(std::size_t(m.kh) * m.kw * m.cin * m.co_stride, 0.0f);
    float *mk = storage_.back().data();
    for (std::size_t i = 0; i < std::size_t(m.kh) * m.kw * m.cin; ++i) {
      std::copy_n(a.kernel + i * a.co_stride, a.cout, mk + i * m.co_stride);
      std::copy_n(b.kernel + i * b.co_stride, b.cout, mk + i * m.co_stride + a.cout);
    }
    storage_.emplace_back(std::size_t(m.co_stride), 0.0f);
    float *mb = storage_.back().data();
    std::copy_n(a.bias, a.cout, mb);
    std::copy_n(b.bias, b.cout, mb + a.cout);
    m.kernel = mk;
    m.bias = mb;
    cube_reduce_ = m;
  }

  // Keras stores the transposed-conv kernel as [5][5][1][64]: already [ky][kx][ci].
  const LayerSpec &d = layer(kIntDeconv);
  deconv_kernel_ = model.find(kernel_name(d))->data;
  deconv_bias_ = model.find(bias_name(d))->data[0];
}

} // namespace polar::pfadn

#pragma once
// What the PFADN layer tests share (pfadn_layers_test, pfadn_layers_bf16_test,
// pfadn_transposed_conv_test): HWC tensors inside a guard band, random inputs with NaN in
// the padding lanes and the guard (a kernel that reads them fails), random weights, and the
// tiers' tolerance against the reference.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "kernels/pfadn_layers.h"

namespace polar::kernels::layer_test {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kSentinel = -12345.0f;
constexpr int kGuard = 2; // pixels of guard band around every view

// |tier - reference| <= 1e-5 * max(1, |reference|)
inline bool close(float ref, float got) {
  if (std::isnan(ref) || std::isnan(got))
    return false;
  return std::abs(got - ref) <= 1e-5f * std::max(1.0f, std::abs(ref));
}

// An HWC tensor inside a buffer with a guard band of kGuard pixels on every side.
struct Tensor {
  std::vector<float> buffer;
  TensorView view;
  int full_width = 0;

  Tensor(int width, int height, int channels, int pixel_stride, float fill) {
    full_width = width + 2 * kGuard;
    buffer.assign(std::size_t(full_width) * (height + 2 * kGuard) * pixel_stride, fill);
    view.width = width;
    view.height = height;
    view.channels = channels;
    view.pixel_stride = pixel_stride;
    view.row_stride = std::ptrdiff_t(full_width) * pixel_stride;
    view.data = buffer.data() + kGuard * view.row_stride + kGuard * pixel_stride;
  }
  float *at(int x, int y) { return view.data + y * view.row_stride + std::ptrdiff_t(x) * view.pixel_stride; }
  // Position of buffer element i relative to the view: x, y, channel.
  std::string where(std::size_t i) const {
    const int ps = view.pixel_stride;
    const long pixel = long(i) / ps;
    std::ostringstream s;
    s << "x=" << pixel % full_width - kGuard << " y=" << pixel / full_width - kGuard << " channel=" << long(i) % ps;
    return s.str();
  }
};

// Random values in [-1, 1) in the real channels of the view; NaN in padding lanes and guard.
inline Tensor random_input(int width, int height, int channels, int pixel_stride, std::mt19937 &rng) {
  Tensor t(width, height, channels, pixel_stride, kNaN);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c)
        t.at(x, y)[c] = u(rng);
  return t;
}

struct Weights {
  std::vector<float> kernel, bias;
  ConvWeights w;
  // He-like scale so that sums stay O(1); co padding lanes are zero (kernels/pfadn_layers.h).
  Weights(int k, int cin, int cout, std::mt19937 &rng, int taps_h = -1) {
    const int kh = taps_h > 0 ? taps_h : k;
    w.kh = kh;
    w.kw = k;
    w.cin = cin;
    w.cout = cout;
    w.co_stride = round_up_channels(cout);
    kernel.assign(std::size_t(kh) * k * cin * w.co_stride, 0.0f);
    bias.assign(std::size_t(w.co_stride), 0.0f);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const float scale = std::sqrt(3.0f / float(kh * k * cin));
    for (int tap = 0; tap < kh * k; ++tap)
      for (int ci = 0; ci < cin; ++ci)
        for (int co = 0; co < cout; ++co)
          kernel[(std::size_t(tap) * cin + ci) * w.co_stride + co] = scale * u(rng);
    for (int co = 0; co < cout; ++co)
      bias[std::size_t(co)] = 0.3f * u(rng);
    w.kernel = kernel.data();
    w.bias = bias.data();
  }
};

} // namespace polar::kernels::layer_test

// The shape rules and the rounding of kernels/pfadn_layers_bf16.h, compiled with the
// baseline flags: the reference twin and the AVX512_BF16 kernel both call these.
#include "kernels/pfadn_layers_bf16.h"

#include <cstring>

namespace polar::kernels {

std::uint16_t bf16_bits(float v) {
  std::uint32_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  const std::uint32_t exponent = u & 0x7f800000u, mantissa = u & 0x007fffffu;
  if (exponent == 0x7f800000u && mantissa != 0)
    return std::uint16_t((u >> 16) | 0x0040u); // NaN: keep the sign, make it quiet
  if (exponent == 0)
    return std::uint16_t((u >> 16) & 0x8000u); // zero or denormal (treated as zero)
  // Round to nearest, ties to even: add 0x7fff plus the lowest kept bit, truncate.
  u += 0x7fffu + ((u >> 16) & 1u);
  return std::uint16_t(u >> 16);
}

float bf16_to_float(std::uint16_t bits) {
  const std::uint32_t u = std::uint32_t(bits) << 16;
  float v = 0.0f;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

float round_to_bf16(float v) { return bf16_to_float(bf16_bits(v)); }

namespace {

long weight_words(const ConvWeights &w) { return long(w.kh) * w.kw * ((w.cin + 1) / 2) * w.co_stride; }

} // namespace

bool bf16_conv2d_covers(const Conv2dArgs &a) {
  const ConvWeights &w = *a.weights;
  return w.cin >= kBf16MinConvInChannels && w.cin <= kBf16MaxInChannels && w.cout > 4 && w.co_stride % 8 == 0 &&
         a.out.pixel_stride == w.co_stride && w.kh >= 1 && w.kw >= 1 && w.kh * w.kw <= 49 &&
         weight_words(w) <= kBf16MaxWeightWords;
}

bool bf16_mosaic_conv_covers(const MosaicConvArgs &a) {
  const ConvWeights &w0 = *a.weights[0];
  for (const ConvWeights *w : a.weights)
    if (w->cin != w0.cin || w->cout != w0.cout || w->co_stride != w0.co_stride || w->kh != 2 || w->kw != 2)
      return false;
  // The kernel packs all four parities' weights.
  return w0.cin >= 2 && w0.cin <= kBf16MaxInChannels && w0.co_stride % 8 == 0 && w0.cout <= w0.co_stride &&
         4 * weight_words(w0) <= kBf16MaxWeightWords;
}

const PfadnLayerKernels *pfadn_layers_avx512_bf16() {
  static const PfadnLayerKernels *const table = []() -> const PfadnLayerKernels * {
    const detail::Bf16Entries *bf16 = detail::avx512_bf16_entries();
    const PfadnLayerKernels *fp32 = pfadn_layers_avx512();
    if (!bf16 || !fp32)
      return nullptr;
    // A copy of the fp32 table, so entries added to it are inherited.
    static PfadnLayerKernels copy = *fp32;
    copy.name = "avx512-bf16";
    copy.conv2d = bf16->conv2d;
    copy.mosaic_conv = bf16->mosaic_conv;
    return &copy;
  }();
  return table;
}

} // namespace polar::kernels

#pragma once
// The bf16 precision of the PFADN layers (kernels/precision.h, Precision::Bf16): the
// avx512 tier's table (kernels/pfadn_layers.h) with conv2d and mosaic_conv replaced by
// AVX512_BF16 versions (vdpbf16ps: two bf16 products per fp32 lane, fp32 accumulation).
// Activations stay fp32 in memory; each call rounds its input window and its weights to
// bf16 (round to nearest even) and accumulates in fp32 from an fp32 bias. Every other
// entry — and every shape the rules below do not cover — is the fp32 avx512 kernel, so
// the table inherits entries that others add to the avx512 one.
//
// The covered shapes are a rule of this header, not of one kernel, so that the scalar
// twin (kernels/reference/pfadn_layers_bf16.h) rounds exactly the layers the kernel
// rounds and the tests can hold the kernel to it within the fp32 tiers' tolerance.
// kernels/kernel_set.h hands this table out for Precision::Bf16 (kernel_set_for).
#include <cstdint>

#include "kernels/pfadn_layers.h"

namespace polar::kernels {

// Most input channels a covered conv may have (a bf16 pair holds two adjacent ones).
inline constexpr int kBf16MaxInChannels = 128;
// Most 32-bit words of the bf16 weights of one covered conv (taps x channel pairs x
// co_stride): the per-call stack copy the kernel packs them into (96 KiB).
inline constexpr int kBf16MaxWeightWords = 24576;

// The bits of `v` rounded to bf16 as vcvtneps2bf16 rounds: to nearest, ties to even;
// denormal inputs become zeros of the same sign; a NaN stays a (quiet) NaN.
std::uint16_t bf16_bits(float v);
// The float of a bf16 (exact).
float bf16_to_float(std::uint16_t bits);
// bf16_to_float(bf16_bits(v)).
float round_to_bf16(float v);

// Fewest input channels of a conv2d call the bf16 conv2d rounds. Why not fewer: on a
// development set drawn from the TRAINING split (12 images made like the evaluation set's,
// never the evaluation set), with the default model, rounding every covered layer down to
// 2 input channels cost 0.13 dB S0 PSNR against fp32; the 3x3 12->12 layers alone 0.046 dB,
// the 1x1 12->64 alone 0.018 dB; the 16->16 mosaic block with the 1x1 64->12 layers (this
// rule) 0.018 dB (0.020 dB on 24 images), AoLP MAE within 0.002 degrees throughout. So the 12- and 8-channel
// inputs stay fp32 (the engine may route those layers to other entries anyway).
inline constexpr int kBf16MinConvInChannels = 16;

// Whether the bf16 conv2d rounds this call (else it runs the fp32 kernel): at least
// kBf16MinConvInChannels and at most kBf16MaxInChannels input channels, more than 4
// outputs (the u,v heads, cout 1-2, stay fp32: their vector path runs over input
// channels), co_stride a multiple of 8 and equal to the output's pixel stride, at most 7x7
// taps, weights within kBf16MaxWeightWords. (The kernel itself takes any cin >= 2.)
bool bf16_conv2d_covers(const Conv2dArgs &args);
// The same for one mosaiced-conv block: four 2x2 weight sets of one shape with at least 2
// input channels (the 1->16 block 0 stays fp32: one channel fills only half a pair),
// co_stride a multiple of 8, weights within kBf16MaxWeightWords.
bool bf16_mosaic_conv_covers(const MosaicConvArgs &args);

// The table (name "avx512-bf16"); nullptr where this build did not compile it
// (kernels/avx512_bf16/pfadn_layers.cpp needs a compiler that takes -mavx512bf16). A
// non-null table still needs a CPU with AVX512_BF16 (cpu_has_avx512_bf16()).
const PfadnLayerKernels *pfadn_layers_avx512_bf16();

namespace detail {
// The two AVX512_BF16 entries, from kernels/avx512_bf16/pfadn_layers.cpp (nullptr where
// not compiled); pfadn_layers_avx512_bf16() (compiled with the baseline flags, so that
// asking for it runs no AVX-512 code) puts them into a copy of the avx512 table.
struct Bf16Entries {
  void (*conv2d)(const Conv2dArgs &);
  void (*mosaic_conv)(const MosaicConvArgs &);
};
const Bf16Entries *avx512_bf16_entries();
} // namespace detail

} // namespace polar::kernels

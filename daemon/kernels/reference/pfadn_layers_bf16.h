#pragma once
// The scalar twin of the bf16 PFADN layers (kernels/pfadn_layers_bf16.h): the reference
// kernels (kernels/reference/pfadn_layers.h) with the input window and the weights of
// every call the bf16 rules cover rounded to bf16 exactly as the kernel rounds them
// (bf16_bits), each product taken in fp32 (a product of two bf16 values is exact there)
// and accumulated in fp32 from the bias in the reference's order. The kernel differs
// from it only in the order of those additions, as the fp32 tiers differ from the fp32
// reference, so the tests hold it to the same 1e-5 relative tolerance
// (tests/unit/kernels/pfadn_layers_bf16_test.cpp). Calls the rules do not cover, and the
// other entries, are the fp32 reference's.
#include "kernels/pfadn_layers.h"

namespace polar::kernels {

// The reference table with these two entries (name "reference-bf16").
const PfadnLayerKernels &pfadn_layers_reference_bf16();

namespace reference_bf16 {
void conv2d(const Conv2dArgs &args);
void mosaic_conv(const MosaicConvArgs &args);
} // namespace reference_bf16

} // namespace polar::kernels

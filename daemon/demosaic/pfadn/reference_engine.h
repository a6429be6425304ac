#pragma once
// The plain scalar implementation of every PFADN layer: the oracle for the optimised
// kernel tiers, written for clarity over speed (~seconds per megapixel). Semantics of
// each layer are specified in kernels.h; the Keras border behaviour around them in
// tiling.h.
#include "demosaic/pfadn/kernels.h"

namespace polar::pfadn {

const Kernels &reference_kernels();

namespace reference {
void conv2d(const Conv2dArgs &args);
void mosaic_conv(const MosaicConvArgs &args);
void transposed_conv(const TransposedConvArgs &args);
void upsample_bilinear(const UpsampleArgs &args);
} // namespace reference

} // namespace polar::pfadn

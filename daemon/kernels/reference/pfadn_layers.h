#pragma once
// The plain scalar implementation of every PFADN layer: the reference kernels, the
// oracle for the optimised tiers, written for clarity over speed (~seconds per
// megapixel). The semantics of each layer are specified in kernels/pfadn_layers.h; the
// Keras border behaviour around them in demosaic/pfadn/tile_forward.h. The optimised
// tiers call these for shapes their vector paths do not cover.
#include "kernels/pfadn_layers.h"

namespace polar::kernels {

// The table of the functions below (name "reference").
const PfadnLayerKernels &pfadn_layers_reference();

namespace reference {
void conv2d(const Conv2dArgs &args);
void mosaic_conv(const MosaicConvArgs &args);
void transposed_conv(const TransposedConvArgs &args);
void upsample_bilinear(const UpsampleArgs &args);
void conv2d_planar(const PlanarConvArgs &args);
void conv2d_hwc_to_planar(const HwcToPlanarConvArgs &args);
void conv2d_planar_to_hwc(const PlanarToHwcConvArgs &args);
} // namespace reference

} // namespace polar::kernels

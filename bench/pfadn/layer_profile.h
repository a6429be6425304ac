#pragma once
// Per-layer timing: a kernel table that forwards to a tier and clocks every call, keyed
// by the layer's shape (the 3x3 12->12 slot holds the five layers of that shape).
#include "core/image.h"
#include "demosaic/pfadn/model.h"
#include "kernels/pfadn_layers.h"
#include "options.h"

namespace pfadn_bench {

// Times `best` layer by layer on `mosaic` for each --threads value and prints the table;
// peak512 / peak256: the FMA peaks of fma_peak.h for the "% of the FMA peak" figure.
void print_layer_profile(const Options &o, const polar::pfadn::Model &model, const polar::ImageF &mosaic,
                         const polar::kernels::PfadnLayerKernels &best, double peak512, double peak256);

} // namespace pfadn_bench

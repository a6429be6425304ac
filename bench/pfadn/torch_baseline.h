#pragma once
// PyTorch on the same frame, through bench/pfadn_torch.py (the network of
// training/pfadn_torch.py): the model goes over as a model file, the mosaic and the
// outputs as raw float32 files in a temporary folder.
#include <utility>
#include <vector>

#include "core/image.h"
#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/model.h"
#include "options.h"
#include "timing.h"

namespace pfadn_bench {

// Prints PyTorch's time per --threads value, the ratio to `our_ms` and the agreement of
// its raw outputs with `ours`; a skip line when /usr/bin/python3 cannot import torch.
void run_torch(const Options &o, const polar::pfadn::Model &model, const polar::ImageF &mosaic,
               const polar::pfadn::RawOutputs &ours, const std::vector<std::pair<int, EngineTiming>> &our_ms);

} // namespace pfadn_bench

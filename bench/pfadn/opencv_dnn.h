#pragma once
// The same network as a cv::dnn graph, timed on the same frame beside the engine.
#include <utility>
#include <vector>

#include "core/image.h"
#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/model.h"
#include "options.h"
#include "timing.h"

namespace pfadn_bench {

// Prints OpenCV DNN's time per --threads value, the ratio to `our_ms` (the engine's best
// tier) and the agreement of its raw outputs with `ours`.
void run_opencv(const Options &o, const polar::pfadn::Model &model, const polar::ImageF &mosaic,
                const polar::pfadn::RawOutputs &ours, const std::vector<std::pair<int, EngineTiming>> &our_ms);

} // namespace pfadn_bench

#pragma once
// Clocks and the timing of whole frames through the engine, shared by every section of
// polar-pfadn-bench; and the agreement of another implementation's outputs with ours.
#include <chrono>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "core/image.h"
#include "core/polar_planes.h"
#include "demosaic/pfadn/engine.h"
#include "kernels/pfadn_layers.h"

namespace pfadn_bench {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v);

// Kernel calls are clocked in thread CPU time: on a shared machine wall time would also
// count the time the thread waited for a core.
double thread_seconds();
double process_seconds();
double seconds_since(double t0); // thread seconds

// Wall and process CPU milliseconds of each run.
struct Runs {
  std::vector<double> wall_ms, cpu_ms;
};
Runs time_runs(int runs, const std::function<void()> &work);

struct EngineTiming {
  double median_ms = 0;
  double min_ms = 0;
  double cpu_ms = 0; // median process CPU time per frame, all threads
};

// An engine with the layer kernels `layers` (and the selected tier's AoLP kernel);
// exits on error.
std::unique_ptr<polar::pfadn::Engine> make_engine(const polar::pfadn::Model &model,
                                                  const polar::kernels::PfadnLayerKernels &layers, int threads,
                                                  int tile, int tile_height = 0); // 0: square
// One warm-up frame, then `runs` timed ones.
EngineTiming time_engine(polar::pfadn::Engine &engine, const polar::ImageF &mosaic, int runs,
                         polar::PolarPlanes &planes, polar::pfadn::RawOutputs &raw);

// Largest |a - b| over the interior (away from the border effects of both graphs).
struct Agreement {
  double max_abs = 0;
  double scale = 0; // max |reference| there
};
Agreement compare_interior(const polar::ImageF &ours, const std::vector<float> &theirs, int margin);

// The timing of the engine (best tier) with `threads`, or null.
const EngineTiming *timing_for(const std::vector<std::pair<int, EngineTiming>> &ours, int threads);

} // namespace pfadn_bench

#pragma once
// The PFADN inference engine: one model, frames in, polarization planes out.
//
// A frame is split into tiles (tile_plan.h; default 320x320) that run on a worker pool
// shared by all frames; each worker owns scratch memory sized once for the largest tile
// and reused. Frames can be submitted while earlier ones are still running; their
// completion callbacks run in submission order (core/thread_pool.h).
//
// Mosaic phase: the network only knows the phase it was trained on (the model's mosaic
// layout; the sensor's own 90 45 / 135 0 for the authors' weights). A frame in that
// phase runs as is. For another phase the frame is padded by one pixel on both sides of
// each axis that is off by one, with reflect-101 padding (column -1 := column 1,
// column W := column W-2, likewise rows), which puts every filter where the network
// expects it and copies real pixels of the right filter into the pad; the network runs
// on the padded frame and the pad is cropped from the outputs. Away from the image
// border (beyond the network's ~12 px reach) this is exactly the network's response to
// the same scene seen in its own phase; at the border it is the network's border
// behaviour on a mirrored mosaic. (Mirroring the whole image instead would not be exact
// anywhere, since the network is not mirror-symmetric.)
#include <functional>
#include <memory>
#include <vector>

#include "core/image.h"
#include "core/mosaic_phase.h"
#include "core/polar_planes.h"
#include "core/status.h"
#include "core/thread_pool.h"
#include "demosaic/pfadn/model.h"
#include "demosaic/pfadn/prepared_weights.h"
#include "demosaic/pfadn/tile_forward.h"
#include "demosaic/pfadn/tile_plan.h"
#include "demosaic/pfadn/tile_scratch.h"
#include "kernels/kernel_set.h"

namespace polar::pfadn {

struct EngineOptions {
  // 320: the halo (the MACs a tile recomputes around itself) is 6.9% of the network's
  // at 2448x2048 against 18% at 128 and 8.4% at 256, the scratch ~38 MiB per worker,
  // and a full frame still has 56 tiles to balance over the workers. Larger tiles cut
  // the halo further (5.9% at 384, 3.8% at 512) but measured no faster: their tensors
  // leave the caches. Measured with polar-pfadn-bench --tile T (the halo: the computed
  // GMAC of its per-layer table against the network's 4300 MAC per pixel).
  int tile_width = 320;  // even, >= 8
  int tile_height = 320; // even, >= 8
  // Workers of the engine's own pool when `pool` is null (0 = one per core).
  int threads = 0;
  std::shared_ptr<ThreadPool> pool; // a pool shared with other engines
  // Required: the layer kernels and the AoLP kernel of one tier (kernels::select_kernel_set(),
  // or kernel_set_for() / the reference tables in tests); create() refuses null tables.
  kernels::KernelSet kernels;
};

// The network's raw outputs at full resolution: intensity in the model's own units
// (Model::intensity_meaning) and the normalised doubled-angle vector (u, v).
struct RawOutputs {
  ImageF intensity;
  ImageF u;
  ImageF v;
};

class Engine {
public:
  // Validates the model and the options; allocates all scratch memory.
  static Result<std::unique_ptr<Engine>> create(Model model, EngineOptions options = {});
  // Waits until the pool is idle (every submitted frame delivered); not from a worker.
  ~Engine();

  // Demosaics one frame and returns when it is done. `out` (and `raw`, if given) are
  // resized. S0, S1, S2 in normalised input units, AoLP in [-pi/2, pi/2), DoLP in [0, 1]
  // (core/polar_planes.h).
  Status run(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, RawOutputs *raw = nullptr);

  // Queues one frame and returns at once; the error (bad size) is returned before
  // anything is queued. `mosaic`, `out` and `raw` must stay alive and untouched until
  // `done` has been called (on a worker thread, after the done of every earlier frame of
  // the pool). `done` must not block on the pool.
  Status submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, RawOutputs *raw,
                std::function<void()> done);

  const Model &model() const { return model_; }
  const kernels::KernelSet &kernels() const { return options_.kernels; }
  ThreadPool &pool() { return *pool_; }
  int tile_width() const { return options_.tile_width; }
  int tile_height() const { return options_.tile_height; }
  // Scratch memory of one worker, in bytes.
  std::size_t scratch_bytes_per_worker() const;

private:
  struct Frame;
  Engine(Model model, EngineOptions options);
  Result<std::shared_ptr<Frame>> prepare(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, RawOutputs *raw);
  void run_tile_of(Frame &frame, int worker, std::size_t index);

  Model model_;
  EngineOptions options_;
  std::unique_ptr<PreparedWeights> weights_;
  std::shared_ptr<ThreadPool> pool_;
  std::vector<TileScratch> scratch_; // one per pool worker
};

} // namespace polar::pfadn

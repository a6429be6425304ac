#pragma once
// Frames in, polarization planes out, on a worker pool: what polard's pipeline and
// `polarctl demosaic` run, whatever the method (demosaic_factory.h builds one from
// DemosaicSettings). A classical method demosaics a frame on one worker, each worker with
// its own Demosaicer, so that successive frames run side by side; PFADN spreads each
// frame's tiles over every worker (demosaic/pfadn/engine.h). Frames may be submitted
// while earlier ones still run; completions come in submission order
// (core/thread_pool.h).
#include <functional>
#include <string>

#include "core/image.h"
#include "core/mosaic_phase.h"
#include "core/polar_planes.h"
#include "core/status.h"
#include "core/thread_pool.h"

namespace polar {

// What a frame demosaicer runs, for status and published headers.
struct DemosaicDescription {
  std::string method;      // "pfadn", "bilinear", ...
  std::string model_name;  // pfadn: the model's name; empty for the classical methods
  std::string kernel_tier; // the kernel tier its inner loops run on (kernels/kernel_set.h)
  int threads = 0;         // workers of its pool
};

class FrameDemosaicer {
public:
  // Called once per frame with the frame's result, on a worker of the pool (or on the
  // submitting thread when nothing is queued before it), after the done of every
  // earlier frame. Must not block on the pool.
  using Done = std::function<void(Status)>;

  virtual ~FrameDemosaicer() = default;

  // Queues one frame and returns at once. `mosaic` and `out` must stay alive and
  // untouched until `done` runs; `out` is resized. A frame the method refuses (odd or
  // too small a size) reaches `done` as an error, in order like any other.
  virtual void submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, Done done) = 0;
  // Demosaics one frame and returns its result when done. Not from a worker of the pool.
  Status run(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out);

  virtual const DemosaicDescription &description() const = 0;
  // The pool the frames run on: frames that never reach the demosaicer (a decoding
  // error) keep their place in the order through it.
  virtual ThreadPool &pool() = 0;
};

} // namespace polar

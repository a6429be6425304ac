#pragma once
// A classical method (demosaic/demosaicer.h) as a FrameDemosaicer: one Demosaicer per
// worker of the pool, each with its own row buffers, and one frame per worker, so that
// successive frames run side by side without locks.
#include <memory>
#include <string_view>
#include <vector>

#include "demosaic/demosaicer.h"
#include "demosaic/frame_demosaicer.h"
#include "kernels/kernel_set.h"

namespace polar {

class PerWorkerDemosaicer final : public FrameDemosaicer {
public:
  // The error names an unknown method and the accepted ones.
  static Result<std::unique_ptr<PerWorkerDemosaicer>> create(std::string_view method,
                                                             const kernels::KernelSet &kernels,
                                                             std::shared_ptr<ThreadPool> pool);

  void submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, Done done) override;
  const DemosaicDescription &description() const override { return description_; }
  ThreadPool &pool() override { return *pool_; }

private:
  PerWorkerDemosaicer() = default;

  std::shared_ptr<ThreadPool> pool_;
  std::vector<std::unique_ptr<Demosaicer>> per_worker_; // index = worker
  DemosaicDescription description_;
};

} // namespace polar

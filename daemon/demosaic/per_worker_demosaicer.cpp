#include "demosaic/per_worker_demosaicer.h"

#include <string>

namespace polar {

Result<std::unique_ptr<PerWorkerDemosaicer>> PerWorkerDemosaicer::create(std::string_view method,
                                                                         const kernels::KernelSet &kernels,
                                                                         std::shared_ptr<ThreadPool> pool) {
  std::unique_ptr<PerWorkerDemosaicer> d(new PerWorkerDemosaicer);
  for (int i = 0; i < pool->size(); ++i) {
    auto made = make_classical_demosaicer(method, kernels);
    if (!made.ok())
      return made.status();
    d->per_worker_.push_back(std::move(*made));
  }
  d->description_.method = std::string(method);
  d->description_.kernel_tier = std::string(kernels.tier_name());
  d->description_.threads = pool->size();
  d->pool_ = std::move(pool);
  return d;
}

void PerWorkerDemosaicer::submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, Done done) {
  auto result = std::make_shared<Status>();
  pool_->submit(
      1,
      [this, &mosaic, phase, &out, result](int worker, std::size_t) {
        *result = per_worker_[std::size_t(worker)]->demosaic(mosaic, phase, out);
      },
      [result, done = std::move(done)] { done(std::move(*result)); });
}

} // namespace polar

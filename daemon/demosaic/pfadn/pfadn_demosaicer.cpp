#include "demosaic/pfadn/pfadn_demosaicer.h"

#include "demosaic/pfadn/model_file.h"

namespace polar {

PfadnDemosaicer::PfadnDemosaicer(std::unique_ptr<pfadn::Engine> engine) : engine_(std::move(engine)) {
  description_.method = "pfadn";
  description_.model_name = engine_->model().name;
  description_.kernel_tier = std::string(engine_->kernels().tier_name());
  description_.threads = engine_->pool().size();
}

void PfadnDemosaicer::submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, Done done) {
  Status queued = engine_->submit(mosaic, phase, out, nullptr, [done] { done(Status{}); });
  if (!queued.ok()) // refused before anything was queued: answer in order all the same
    engine_->pool().submit(0, {}, [done = std::move(done), queued] { done(queued); });
}

Status PfadnDemosaicer::demosaic_with_raw(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out,
                                          pfadn::RawOutputs &raw) {
  return engine_->run(mosaic, phase, out, &raw);
}

Result<std::unique_ptr<PfadnDemosaicer>> make_pfadn_demosaicer(const std::string &model_path,
                                                               pfadn::EngineOptions options) {
  auto model = pfadn::load_model_file(model_path);
  if (!model)
    return model.status();
  auto engine = pfadn::Engine::create(std::move(*model), std::move(options));
  if (!engine)
    return Status::error("model file '" + model_path + "': " + engine.message());
  return std::make_unique<PfadnDemosaicer>(std::move(*engine));
}

} // namespace polar

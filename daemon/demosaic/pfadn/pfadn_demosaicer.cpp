#include "demosaic/pfadn/pfadn_demosaicer.h"

#include "demosaic/pfadn/model_file.h"

namespace polar {

Status PfadnDemosaicer::demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) {
  return engine_->run(mosaic, phase, out);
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

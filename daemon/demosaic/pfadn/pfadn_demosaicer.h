#pragma once
// PFADN behind the common Demosaicer interface (demosaic/demosaicer.h): what the daemon
// and `polarctl demosaic` run. demosaic_with_raw() is the same path with the network's
// raw outputs as well (golden-conformance tests, debugging).
#include <memory>
#include <string>
#include <string_view>

#include "demosaic/demosaicer.h"
#include "demosaic/pfadn/engine.h"

namespace polar {

class PfadnDemosaicer final : public Demosaicer {
public:
  explicit PfadnDemosaicer(std::unique_ptr<pfadn::Engine> engine) : engine_(std::move(engine)) {}
  std::string_view name() const override { return "pfadn"; }
  Status demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) override;
  Status demosaic_with_raw(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, pfadn::RawOutputs &raw);
  pfadn::Engine &engine() { return *engine_; }

private:
  std::unique_ptr<pfadn::Engine> engine_;
};

// Loads and validates a model file and builds the engine (tile size, threads, kernels
// from `options`). The error names the file and the problem.
Result<std::unique_ptr<PfadnDemosaicer>> make_pfadn_demosaicer(const std::string &model_path,
                                                               pfadn::EngineOptions options = {});

} // namespace polar

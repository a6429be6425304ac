#pragma once
// PFADN as a FrameDemosaicer (demosaic/frame_demosaicer.h): a model file loaded and
// validated, its engine (demosaic/pfadn/engine.h) spreading each frame's tiles over the
// pool. demosaic_with_raw() runs one frame with the network's raw outputs as well
// (golden-conformance tests, debugging).
#include <memory>
#include <string>

#include "demosaic/frame_demosaicer.h"
#include "demosaic/pfadn/engine.h"

namespace polar {

class PfadnDemosaicer final : public FrameDemosaicer {
public:
  explicit PfadnDemosaicer(std::unique_ptr<pfadn::Engine> engine);

  void submit(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, Done done) override;
  Status demosaic_with_raw(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out, pfadn::RawOutputs &raw);
  const DemosaicDescription &description() const override { return description_; }
  ThreadPool &pool() override { return engine_->pool(); }
  pfadn::Engine &engine() { return *engine_; }

private:
  std::unique_ptr<pfadn::Engine> engine_;
  DemosaicDescription description_;
};

// Loads and validates a model file and builds the engine (tile size, threads or pool,
// kernels from `options`). The error names the file and the problem.
Result<std::unique_ptr<PfadnDemosaicer>> make_pfadn_demosaicer(const std::string &model_path,
                                                               pfadn::EngineOptions options = {});

} // namespace polar

#include "demosaic/demosaic_factory.h"

#include <algorithm>
#include <filesystem>

#include "demosaic/per_worker_demosaicer.h"
#include "demosaic/pfadn/pfadn_demosaicer.h"

namespace polar {

std::vector<std::string> demosaic_methods() {
  std::vector<std::string> methods = {"pfadn"};
  for (const auto &m : classical_methods())
    methods.push_back(m);
  return methods;
}

std::string demosaic_method_list() {
  std::string out;
  for (const auto &m : demosaic_methods())
    out += (out.empty() ? "" : ", ") + m;
  return out;
}

std::string default_model_path() {
  // An installed polard (cmake --install) uses the installed copy; a build tree, whose
  // install prefix usually holds none, uses the source tree's models/.
  const std::string installed = std::string(POLAR_INSTALLED_MODEL_DIR) + "/pfadn-default.pfadn";
  std::error_code ec;
  if (std::filesystem::exists(installed, ec))
    return installed;
  return std::string(POLAR_DEFAULT_MODEL_DIR) + "/pfadn-default.pfadn";
}

Result<std::unique_ptr<FrameDemosaicer>> make_demosaicer(const DemosaicSettings &settings,
                                                         const kernels::KernelSet &kernels,
                                                         std::shared_ptr<ThreadPool> pool) {
  const std::vector<std::string> methods = demosaic_methods();
  if (std::find(methods.begin(), methods.end(), settings.method) == methods.end())
    return Status::error("demosaic method '" + settings.method + "' is not one of " + demosaic_method_list());
  if (settings.method != "pfadn") {
    if (!pool)
      pool = std::make_shared<ThreadPool>(settings.threads);
    auto classical = PerWorkerDemosaicer::create(settings.method, kernels, std::move(pool));
    if (!classical.ok())
      return classical.status();
    return std::unique_ptr<FrameDemosaicer>(std::move(*classical));
  }
  std::string path = settings.model;
  if (path.empty()) {
    path = default_model_path();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
      return Status::error("method pfadn needs a model file: no model given and the default model '" + path +
                           "' is not installed (import one with `polarctl model import-keras IN.h5 -o OUT`)");
  }
  // The precision of the layers: never a silent fallback to another one.
  auto layers = kernels::with_precision(kernels, settings.precision);
  if (!layers.ok())
    return layers.status();
  pfadn::EngineOptions options;
  options.threads = settings.threads;
  options.pool = std::move(pool);
  options.tile_width = options.tile_height = settings.tile;
  options.kernels = *layers;
  auto pfadn = make_pfadn_demosaicer(path, options);
  if (!pfadn.ok())
    return pfadn.status();
  return std::unique_ptr<FrameDemosaicer>(std::move(*pfadn));
}

} // namespace polar

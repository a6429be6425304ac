#include "demosaic/demosaic_factory.h"

namespace polar {

std::string demosaic_method_list() {
  std::string out;
  for (const auto &m : classical_methods())
    out += (out.empty() ? "" : ", ") + m;
  return out;
}

Result<std::unique_ptr<Demosaicer>> make_demosaicer(const DemosaicSettings &settings) {
  return make_classical_demosaicer(settings.method);
}

} // namespace polar

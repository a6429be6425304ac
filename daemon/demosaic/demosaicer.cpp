#include "demosaic/demosaicer.h"

#include "demosaic/bicubic.h"
#include "demosaic/bilinear.h"
#include "demosaic/intensity_correlation.h"
#include "demosaic/superpixel.h"
#include "kernels/kernel_set.h"

namespace polar {

Status check_mosaic_size(const ImageF &mosaic) {
  const int w = mosaic.width();
  const int h = mosaic.height();
  if (w >= 2 && h >= 2 && w % 2 == 0 && h % 2 == 0)
    return {};
  return Status::error("mosaic is " + std::to_string(w) + "x" + std::to_string(h) +
                       ": width and height must be even and at least 2, so that the image is whole 2x2 "
                       "polarizer cells");
}

std::vector<std::string> classical_methods() { return {"superpixel", "bilinear", "bicubic", "ic"}; }

Result<std::unique_ptr<Demosaicer>> make_classical_demosaicer(std::string_view method,
                                                              const kernels::KernelSet &kernels) {
  if (!kernels.polar_math || !kernels.demosaic_rows)
    return Status::error("demosaic method '" + std::string(method) +
                         "': the kernel set has no polar_math or demosaic_rows table (use kernels::select_kernel_set())");
  std::unique_ptr<Demosaicer> d;
  if (method == "superpixel")
    d = std::make_unique<SuperpixelDemosaicer>(*kernels.demosaic_rows, *kernels.polar_math);
  else if (method == "bilinear")
    d = std::make_unique<BilinearDemosaicer>(*kernels.demosaic_rows, *kernels.polar_math);
  else if (method == "bicubic")
    d = std::make_unique<BicubicDemosaicer>(*kernels.demosaic_rows, *kernels.polar_math);
  else if (method == "ic")
    d = std::make_unique<IntensityCorrelationDemosaicer>(*kernels.polar_math);
  if (d)
    return d;
  std::string list;
  for (const auto &m : classical_methods())
    list += (list.empty() ? "" : ", ") + m;
  return Status::error("demosaic method '" + std::string(method) + "' is not one of " + list);
}

} // namespace polar

#pragma once
// One interface for every demosaicing method: a normalised mosaic and its phase in,
// full-resolution S0, S1, S2, AoLP and DoLP out (core/polar_planes.h for the units).
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/mosaic_phase.h"
#include "core/polar_planes.h"
#include "core/status.h"

namespace polar {

namespace kernels {
struct KernelSet;
}

class Demosaicer {
public:
  virtual ~Demosaicer() = default;
  virtual std::string_view name() const = 0;
  // `mosaic` must have even width and height of at least 2; `out` is resized. Never throws
  // on bad input: returns an error naming the problem.
  virtual Status demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) = 0;
};

// Validates the common preconditions (even, non-empty); used by every method.
Status check_mosaic_size(const ImageF &mosaic);

// The classical methods by name: "superpixel", "bilinear", "bicubic", "ic", computing
// with the (static) tables of `kernels` (kernels/kernel_set.h).
std::vector<std::string> classical_methods();
Result<std::unique_ptr<Demosaicer>> make_classical_demosaicer(std::string_view method,
                                                              const kernels::KernelSet &kernels);

} // namespace polar

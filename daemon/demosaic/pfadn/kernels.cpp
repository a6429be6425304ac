#include "demosaic/pfadn/kernels.h"

#include "kernels/pfadn_layers.h"

namespace polar::pfadn {

const Kernels &default_kernels() { return kernels::pfadn_layers_active(); }

} // namespace polar::pfadn

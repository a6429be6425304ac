#pragma once
// What polar-pfadn-bench runs: the model and the synthetic full frame.
#include <optional>
#include <string>

#include "core/image.h"
#include "demosaic/pfadn/model.h"
#include "options.h"

namespace pfadn_bench {

// --model FILE, else the authors' camera model imported from
// $POLAR_SHARED_DIR/models/PFADN_camera_model_14_11.h5; nullopt when neither exists.
// `origin` says which. Exits on a file that does not load.
std::optional<polar::pfadn::Model> load_model(const Options &o, std::string &origin);

// A mosaic with structure at every scale (gradients, edges, texture, noise) in [0, 1].
polar::ImageF synthetic_mosaic(int width, int height, unsigned seed);

} // namespace pfadn_bench

#include "inputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "model_import/keras_import.h"
#include "demosaic/pfadn/model_file.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

std::optional<Model> load_model(const Options &o, std::string &origin) {
  if (!o.model_path.empty()) {
    auto m = load_model_file(o.model_path);
    if (!m) {
      std::fprintf(stderr, "polar-pfadn-bench: %s\n", m.message().c_str());
      std::exit(1);
    }
    origin = o.model_path;
    return std::move(*m);
  }
  const char *shared = std::getenv("POLAR_SHARED_DIR");
  const std::filesystem::path h5 =
      std::filesystem::path(shared && *shared ? shared : POLAR_SHARED_DIR) / "models" / "PFADN_camera_model_14_11.h5";
  if (!std::filesystem::exists(h5))
    return std::nullopt;
  auto m = import_keras_h5(h5.string());
  if (!m) {
    std::fprintf(stderr, "polar-pfadn-bench: importing %s: %s\n", h5.c_str(), m.message().c_str());
    std::exit(1);
  }
  origin = h5.string() + " (Keras import)";
  return std::move(*m);
}

ImageF synthetic_mosaic(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float f1 = 0.004f + 0.004f * u(rng), f2 = 0.03f + 0.02f * u(rng), phase = 6.28f * u(rng);
  ImageF m(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float smooth = 0.45f + 0.25f * std::sin(f1 * float(x) + phase) * std::cos(f1 * float(y));
      const float texture = 0.1f * std::sin(f2 * float(x + 2 * y));
      const float edge = ((x / 97 + y / 61) % 2) ? 0.15f : 0.0f;
      const float filter = 0.05f * float((x & 1) + 2 * (y & 1)); // a polarised signal
      m.at(x, y) = std::clamp(smooth + texture + edge + filter + 0.02f * (u(rng) - 0.5f), 0.0f, 1.0f);
    }
  return m;
}

} // namespace pfadn_bench

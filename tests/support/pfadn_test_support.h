#pragma once
// Helpers shared by the PFADN tests (tests/unit/demosaic/pfadn/, tests/unit/kernels/):
// where the shared data lives, imported models (cached per process), random models and
// mosaics with fixed seeds, the kernel set of the reference layers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "core/image.h"
#include "model_import/keras_import.h"
#include "demosaic/pfadn/model.h"
#include "demosaic/pfadn/network.h"
#include "kernels/kernel_set.h"
#include "kernels/reference/pfadn_layers.h"

namespace pfadn_test {

inline std::filesystem::path shared_dir() { return POLAR_SHARED_DIR; }
inline std::filesystem::path models_dir() { return shared_dir() / "models"; }
inline std::filesystem::path golden_dir() { return shared_dir() / "golden"; }

// A path for `name` in a scratch folder of gtest's temporary directory, made if missing.
inline std::string temp_path(const std::string &folder, const std::string &name) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / folder;
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

#define PFADN_REQUIRE_SHARED(path)                                                                                  \
  do {                                                                                                              \
    if (!std::filesystem::exists(path))                                                                             \
      GTEST_SKIP() << "shared reference data not found at " << (path).string()                                     \
                   << " (POLAR_SHARED_DIR); these tests read the authors' weights and golden outputs in place";     \
  } while (0)

// The scalar reference layers (kernels/reference/pfadn_layers.h) with the selected
// tier's other families (the AoLP of the engine's per-pixel finish).
inline polar::kernels::KernelSet reference_layers() {
  polar::kernels::KernelSet set = polar::kernels::select_kernel_set();
  set.pfadn_layers = &polar::kernels::pfadn_layers_reference();
  return set;
}

// Imports ../shared/models/<stem>.h5 once per process.
inline const polar::pfadn::Model &imported_model(const std::string &stem) {
  static std::map<std::string, polar::pfadn::Model> cache;
  auto it = cache.find(stem);
  if (it == cache.end()) {
    auto m = polar::pfadn::import_keras_h5((models_dir() / (stem + ".h5")).string());
    if (!m)
      ADD_FAILURE() << m.message();
    it = cache.emplace(stem, m ? std::move(*m) : polar::pfadn::Model{}).first;
  }
  return it->second;
}

// A valid model with random weights (fixed seed): He-style scales and small positive
// biases, so that activations neither die nor explode through the ReLUs.
inline polar::pfadn::Model random_model(unsigned seed) {
  using namespace polar::pfadn;
  std::mt19937 rng(seed);
  Model m;
  m.name = "random-" + std::to_string(seed);
  m.architecture = std::string(kArchitectureId);
  m.architecture_version = kArchitectureVersion;
  m.intensity_meaning = IntensityMeaning::S0;
  m.aolp_sign = -1;
  m.provenance.source = "pfadn unit test";
  for (const LayerSpec &l : layers()) {
    const int fan_in = l.kernel * l.kernel * l.in_channels / (l.kind == LayerKind::TransposedConv2d ? 4 : 1);
    std::normal_distribution<float> w(0.0f, std::sqrt(2.0f / float(fan_in)));
    std::uniform_real_distribution<float> b(0.0f, 0.1f);
    Tensor k{kernel_name(l), kernel_shape(l), {}};
    k.data.resize(k.element_count());
    for (float &v : k.data)
      v = w(rng);
    Tensor bias{bias_name(l), {l.out_channels}, {}};
    bias.data.resize(std::size_t(l.out_channels));
    for (float &v : bias.data)
      v = b(rng);
    m.tensors.push_back(std::move(k));
    m.tensors.push_back(std::move(bias));
  }
  return m;
}

// A mosaic with structure at every scale: smooth gradients, edges and noise in [0, 1].
inline polar::ImageF random_mosaic(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float fx = 0.05f + 0.1f * u(rng), fy = 0.05f + 0.1f * u(rng);
  polar::ImageF m(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float smooth = 0.5f + 0.3f * std::sin(fx * float(x)) * std::cos(fy * float(y));
      const float edge = ((x / 17 + y / 13) % 2) ? 0.15f : 0.0f;
      m.at(x, y) = std::clamp(smooth + edge + 0.1f * (u(rng) - 0.5f), 0.0f, 1.0f);
    }
  return m;
}

inline float max_abs_diff(const polar::ImageF &a, const polar::ImageF &b, int *at_x = nullptr, int *at_y = nullptr) {
  float worst = 0.0f;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const float d = std::abs(a.at(x, y) - b.at(x, y));
      if (!(d <= worst)) { // NaN counts as worst
        worst = std::isnan(d) ? INFINITY : d;
        if (at_x) *at_x = x;
        if (at_y) *at_y = y;
      }
    }
  return worst;
}

} // namespace pfadn_test

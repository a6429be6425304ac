#pragma once
// A PFADN model in memory: the weights plus everything the engine must know to turn
// the network's raw outputs into physical units. The on-disk form is
// proto/polar/v1/model.proto (model_file.h reads and writes it); validate() is the one
// place that decides whether a model can run.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/mosaic_phase.h"
#include "core/status.h"

namespace polar::pfadn {

enum class IntensityMeaning { S0, HalfS0 };
std::string_view intensity_meaning_name(IntensityMeaning m); // "s0" | "half_s0"
Result<IntensityMeaning> parse_intensity_meaning(std::string_view text);

struct Provenance {
  std::string source;
  std::string training_data;
  std::string date; // YYYY-MM-DD
  std::string camera_serial;
  std::string tool;
  std::string notes;
};

struct Tensor {
  std::string name;
  std::vector<int> shape;
  std::vector<float> data; // row-major over shape
  std::size_t element_count() const;
};

struct Model {
  std::string name;
  std::string architecture;
  unsigned architecture_version = 0;
  float input_scale = 1.0f;        // network input = input_scale * normalised pixel
  MosaicPhase mosaic_layout{};     // phase (relative to the sensor) the network was trained on
  int aolp_sign = -1;              // AoLP = aolp_sign * 0.5 * atan2(v, u)
  IntensityMeaning intensity_meaning = IntensityMeaning::S0;
  Provenance provenance;
  std::vector<Tensor> tensors;

  // Multiply the raw intensity output by this to get S0 in normalised input units.
  float intensity_to_s0() const {
    return (intensity_meaning == IntensityMeaning::HalfS0 ? 2.0f : 1.0f) / input_scale;
  }
  const Tensor *find(std::string_view tensor_name) const;
  std::size_t parameter_count() const;

  // Everything the engine relies on: known architecture and version, every expected
  // tensor present once with its exact shape and data size, nothing unexpected, finite
  // values, a usable input scale and AoLP sign. The message names the first problem.
  Status validate() const;
};

} // namespace polar::pfadn

#include "demosaic/pfadn/model.h"

#include <cmath>
#include <set>

#include "demosaic/pfadn/network.h"

namespace polar::pfadn {

std::string_view intensity_meaning_name(IntensityMeaning m) {
  return m == IntensityMeaning::HalfS0 ? "half_s0" : "s0";
}

Result<IntensityMeaning> parse_intensity_meaning(std::string_view text) {
  if (text == "s0")
    return IntensityMeaning::S0;
  if (text == "half_s0")
    return IntensityMeaning::HalfS0;
  return Status::error("intensity meaning '" + std::string(text) +
                       "' is not one of s0 (raw output is S0 = I0 + I90), half_s0 (raw output is S0/2)");
}

std::size_t Tensor::element_count() const {
  std::size_t n = 1;
  for (int d : shape)
    n *= d > 0 ? std::size_t(d) : 0;
  return n;
}

const Tensor *Model::find(std::string_view tensor_name) const {
  for (const Tensor &t : tensors)
    if (t.name == tensor_name)
      return &t;
  return nullptr;
}

std::size_t Model::parameter_count() const {
  std::size_t n = 0;
  for (const Tensor &t : tensors)
    n += t.data.size();
  return n;
}

namespace {
std::string shape_text(const std::vector<int> &shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i)
    s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}
} // namespace

Status Model::validate() const {
  if (architecture != kArchitectureId)
    return Status::error("architecture '" + architecture + "' is not supported (expected '" +
                         std::string(kArchitectureId) + "')");
  if (architecture_version != kArchitectureVersion)
    return Status::error("architecture version " + std::to_string(architecture_version) + " of '" +
                         architecture + "' is not supported (expected " + std::to_string(kArchitectureVersion) +
                         ")");
  if (!std::isfinite(input_scale) || input_scale <= 0.0f)
    return Status::error("input scale " + std::to_string(input_scale) + " must be a finite number > 0");
  if (aolp_sign != 1 && aolp_sign != -1)
    return Status::error("AoLP sign " + std::to_string(aolp_sign) + " must be +1 or -1");
  if (mosaic_layout.dx > 1 || mosaic_layout.dy > 1)
    return Status::error("mosaic layout phase must have dx, dy in {0,1}");

  std::set<std::string> seen;
  for (const Tensor &t : tensors) {
    if (!seen.insert(t.name).second)
      return Status::error("tensor '" + t.name + "' appears more than once");
  }
  for (const TensorSpec &spec : expected_tensors()) {
    const Tensor *t = find(spec.name);
    if (!t)
      return Status::error("tensor '" + spec.name + "' is missing (expected shape " + shape_text(spec.shape) +
                           ")");
    if (t->shape != spec.shape)
      return Status::error("tensor '" + spec.name + "' has shape " + shape_text(t->shape) + ", expected " +
                           shape_text(spec.shape));
    if (t->data.size() != t->element_count())
      return Status::error("tensor '" + spec.name + "' holds " + std::to_string(t->data.size()) +
                           " values, its shape " + shape_text(t->shape) + " needs " +
                           std::to_string(t->element_count()));
    for (std::size_t i = 0; i < t->data.size(); ++i)
      if (!std::isfinite(t->data[i]))
        return Status::error("tensor '" + spec.name + "' has a non-finite value (" + std::to_string(t->data[i]) +
                             ") at flat index " + std::to_string(i));
  }
  if (tensors.size() != expected_tensors().size()) {
    for (const Tensor &t : tensors) {
      bool known = false;
      for (const TensorSpec &spec : expected_tensors())
        known = known || spec.name == t.name;
      if (!known)
        return Status::error("tensor '" + t.name + "' is not part of architecture '" + architecture + "' version " +
                             std::to_string(architecture_version));
    }
  }
  return {};
}

} // namespace polar::pfadn

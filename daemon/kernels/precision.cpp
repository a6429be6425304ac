#include "kernels/precision.h"

namespace polar::kernels {

std::string_view precision_name(Precision precision) {
  switch (precision) {
  case Precision::Fp32:
    return "fp32";
  case Precision::Bf16:
    return "bf16";
  }
  return "fp32";
}

std::optional<Precision> parse_precision(std::string_view name) {
  for (const Precision p : {Precision::Fp32, Precision::Bf16})
    if (name == precision_name(p))
      return p;
  return std::nullopt;
}

std::string_view precision_names() { return "fp32, bf16"; }

} // namespace polar::kernels

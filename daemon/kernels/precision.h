#pragma once
// The arithmetic the PFADN layers run in ([demosaic] precision, `polarctl demosaic
// --precision`). fp32 is exact to the authors' network (within the kernel tests'
// tolerances); a reduced precision keeps fp32 accumulation and stores or multiplies in
// fewer bits, and its accuracy loss against fp32 is stated in docs/accuracy.md.
#include <optional>
#include <string_view>

namespace polar::kernels {

enum class Precision { Fp32 = 0, Bf16 = 1 };

// "fp32", "bf16".
std::string_view precision_name(Precision precision);
// The inverse of precision_name(); nullopt for anything else.
std::optional<Precision> parse_precision(std::string_view name);
// The accepted names, for error messages: "fp32, bf16".
std::string_view precision_names();

} // namespace polar::kernels

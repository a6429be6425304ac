#pragma once
// Camera feature values on the command line: text -> polar.v1.FeatureValue (the oneof
// of control.proto) and back, plus a one-line description of a Feature.
#include <optional>
#include <string>
#include <string_view>

#include "polar/v1/control.pb.h"

namespace polarctl {

enum class ValueType { Auto, Int, Float, Bool, String };

// "auto", "int", "float", "bool", "string"; nullopt for anything else.
std::optional<ValueType> parse_value_type(std::string_view name);
inline constexpr const char *kValueTypeNames = "auto, int, float, bool, string";

// Auto: "true"/"false" -> bool, a whole decimal number -> int, another finite number ->
// float, anything else -> string (enumeration entries such as "Mono12p"). The daemon
// accepts an int for a float feature. Returns nullopt (with `error` naming the value and
// what is accepted) when an explicit type does not fit the text.
std::optional<polar::v1::FeatureValue> parse_feature_value(std::string_view text, ValueType type, std::string &error);

// The value as text: 5000, 1.5, true, Mono12p; "(none)" if unset.
std::string feature_value_text(const polar::v1::FeatureValue &value);

// "ExposureTime = 5000 us  (writable, 19..30000 step 1)" and the enumeration entries.
std::string feature_line(const polar::v1::Feature &feature);

} // namespace polarctl

#include "feature_value.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace polarctl {
namespace {

std::optional<std::int64_t> as_int(const std::string &text) {
  if (text.empty())
    return std::nullopt;
  errno = 0;
  char *end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (*end || errno)
    return std::nullopt;
  return std::int64_t(v);
}

std::optional<double> as_float(const std::string &text) {
  if (text.empty())
    return std::nullopt;
  errno = 0;
  char *end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (*end || errno || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<bool> as_bool(const std::string &text) {
  if (text == "true" || text == "True" || text == "1")
    return true;
  if (text == "false" || text == "False" || text == "0")
    return false;
  return std::nullopt;
}

std::string number_text(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

} // namespace

std::optional<ValueType> parse_value_type(std::string_view name) {
  if (name == "auto") return ValueType::Auto;
  if (name == "int") return ValueType::Int;
  if (name == "float") return ValueType::Float;
  if (name == "bool") return ValueType::Bool;
  if (name == "string") return ValueType::String;
  return std::nullopt;
}

std::optional<polar::v1::FeatureValue> parse_feature_value(std::string_view view, ValueType type, std::string &error) {
  const std::string text(view);
  polar::v1::FeatureValue v;
  const auto fail = [&](const char *accepted) -> std::optional<polar::v1::FeatureValue> {
    error = "VALUE '" + text + "' is not " + accepted;
    return std::nullopt;
  };
  switch (type) {
  case ValueType::Auto:
    if (text == "true" || text == "false")
      v.set_bool_value(text == "true");
    else if (auto i = as_int(text))
      v.set_int_value(*i);
    else if (auto f = as_float(text))
      v.set_float_value(*f);
    else
      v.set_string_value(text);
    return v;
  case ValueType::Int:
    if (auto i = as_int(text)) {
      v.set_int_value(*i);
      return v;
    }
    return fail("a 64-bit decimal integer (--type int)");
  case ValueType::Float:
    if (auto f = as_float(text)) {
      v.set_float_value(*f);
      return v;
    }
    return fail("a finite number (--type float)");
  case ValueType::Bool:
    if (auto b = as_bool(text)) {
      v.set_bool_value(*b);
      return v;
    }
    return fail("a boolean: true, false, 1 or 0 (--type bool)");
  case ValueType::String: v.set_string_value(text); return v;
  }
  return fail("a value");
}

std::string feature_value_text(const polar::v1::FeatureValue &value) {
  switch (value.value_case()) {
  case polar::v1::FeatureValue::kIntValue: return std::to_string(value.int_value());
  case polar::v1::FeatureValue::kFloatValue: return number_text(value.float_value());
  case polar::v1::FeatureValue::kBoolValue: return value.bool_value() ? "true" : "false";
  case polar::v1::FeatureValue::kStringValue: return value.string_value();
  case polar::v1::FeatureValue::VALUE_NOT_SET: break;
  }
  return "(none)";
}

std::string feature_line(const polar::v1::Feature &f) {
  std::string line = f.name() + " = " + feature_value_text(f.value());
  if (!f.unit().empty())
    line += " " + f.unit();
  std::string details = f.writable() ? "writable" : "read-only";
  if (f.has_min() || f.has_max()) {
    details += ", " + (f.has_min() ? number_text(f.min()) : std::string()) + ".." +
               (f.has_max() ? number_text(f.max()) : std::string());
    if (f.has_increment())
      details += " step " + number_text(f.increment());
  }
  if (f.enum_entries_size() > 0) {
    details += ", entries:";
    for (const auto &e : f.enum_entries())
      details += " " + e;
  }
  return line + "  (" + details + ")";
}

} // namespace polarctl

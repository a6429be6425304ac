#include "camera/camera_features.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace polar::camera {
namespace {

using T = FeatureType;

constexpr FeatureSpec kFeatures[] = {
    {"ExposureTime", T::Float, false, {"ExposureTime", "ExposureTimeAbs"}, "us"},
    {"Gain", T::Float, false, {"Gain", "GainAbs"}, "dB"},
    {"AcquisitionFrameRate", T::Float, false, {"AcquisitionFrameRate", "AcquisitionFrameRateAbs"}, "Hz"},
    {"Width", T::Integer, true, {"Width", ""}, "px"},
    {"Height", T::Integer, true, {"Height", ""}, "px"},
    {"OffsetX", T::Integer, true, {"OffsetX", ""}, "px"},
    {"OffsetY", T::Integer, true, {"OffsetY", ""}, "px"},
    {"PixelFormat", T::Enumeration, true, {"PixelFormat", ""}, ""},
    {"ReverseX", T::Boolean, true, {"ReverseX", ""}, ""},
    {"ReverseY", T::Boolean, true, {"ReverseY", ""}, ""},
    // Read-only: control.proto's example of a get, and what `polarctl get` users look for.
    {"DeviceTemperature", T::Float, false, {"DeviceTemperature", ""}, "C", false},
    // [camera] trigger = software: one frame per execution (TriggerRequest sends it and
    // answers with the frame; a plain set only fires).
    {"TriggerSoftware", T::Command, false, {"TriggerSoftware", ""}, ""},
};

std::string number_text(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

FeatureError invalid(const FeatureSpec &spec, const FeatureValue &value, const std::string &accepted) {
  return {FeatureErrorCode::InvalidValue, std::string(spec.name),
          std::string(spec.name) + ": value " + feature_value_text(value) + " is not accepted; accepted: " + accepted};
}

std::string value_type_name(const FeatureValue &value) {
  switch (value.index()) {
  case 0:
    return "integer";
  case 1:
    return "float";
  case 2:
    return "boolean";
  default:
    return "string";
  }
}

} // namespace

std::span<const FeatureSpec> allowed_features() { return kFeatures; }

const FeatureSpec *find_allowed_feature(std::string_view name) {
  for (const FeatureSpec &spec : kFeatures)
    if (spec.name == name)
      return &spec;
  return nullptr;
}

std::string allowed_feature_names() {
  std::string names;
  for (const FeatureSpec &spec : kFeatures) {
    if (!names.empty())
      names += ", ";
    names += spec.name;
  }
  return names;
}

std::string writable_feature_names() {
  std::string names;
  for (const FeatureSpec &spec : kFeatures) {
    if (!spec.writable)
      continue;
    if (!names.empty())
      names += ", ";
    names += spec.name;
  }
  return names;
}

std::string_view feature_type_name(FeatureType type) {
  switch (type) {
  case T::Integer:
    return "integer";
  case T::Float:
    return "float";
  case T::Boolean:
    return "boolean";
  case T::Enumeration:
    return "enumeration entry (string)";
  case T::Command:
    return "command (set true to execute it)";
  }
  return "unknown";
}

std::string feature_value_text(const FeatureValue &value) {
  if (const auto *i = std::get_if<std::int64_t>(&value))
    return std::to_string(*i);
  if (const auto *d = std::get_if<double>(&value))
    return number_text(*d);
  if (const auto *b = std::get_if<bool>(&value))
    return *b ? "true" : "false";
  return "\"" + std::get<std::string>(value) + "\"";
}

FeatureResult<FeatureValue> validate_feature_value(const FeatureSpec &spec, const FeatureBounds &bounds,
                                                   const FeatureValue &value) {
  const auto wrong_type = [&] {
    return FeatureError{FeatureErrorCode::InvalidValue, std::string(spec.name),
                        std::string(spec.name) + ": value " + feature_value_text(value) + " is a " +
                            value_type_name(value) + "; accepted: " + std::string(feature_type_name(spec.type))};
  };
  switch (spec.type) {
  case T::Integer: {
    const auto *v = std::get_if<std::int64_t>(&value);
    if (!v)
      return wrong_type();
    const std::int64_t inc = std::max<std::int64_t>(bounds.int_increment, 1);
    std::string accepted = std::to_string(bounds.int_min) + ".." + std::to_string(bounds.int_max);
    if (inc > 1)
      accepted += " in steps of " + std::to_string(inc) + " from " + std::to_string(bounds.int_min);
    if (*v < bounds.int_min || *v > bounds.int_max || (*v - bounds.int_min) % inc != 0)
      return invalid(spec, value, accepted);
    return value;
  }
  case T::Float: {
    double v = 0.0;
    if (const auto *d = std::get_if<double>(&value))
      v = *d;
    else if (const auto *i = std::get_if<std::int64_t>(&value))
      v = double(*i);
    else
      return wrong_type();
    if (!std::isfinite(v) || v < bounds.float_min || v > bounds.float_max)
      return invalid(spec, value,
                     number_text(bounds.float_min) + ".." + number_text(bounds.float_max) +
                         (spec.unit.empty() ? "" : " " + std::string(spec.unit)));
    return FeatureValue(v);
  }
  case T::Boolean:
    if (!std::holds_alternative<bool>(value))
      return wrong_type();
    return value;
  case T::Enumeration: {
    const auto *s = std::get_if<std::string>(&value);
    if (!s)
      return wrong_type();
    if (std::find(bounds.entries.begin(), bounds.entries.end(), *s) == bounds.entries.end()) {
      std::string accepted;
      for (const auto &e : bounds.entries)
        accepted += (accepted.empty() ? "" : ", ") + e;
      return invalid(spec, value, accepted.empty() ? std::string("none available") : accepted);
    }
    return value;
  }
  case T::Command:
    if (value != FeatureValue(true))
      return invalid(spec, value, "true (executes the command)");
    return value;
  }
  return wrong_type();
}

FeatureError command_read_error(const FeatureSpec &spec) {
  return {FeatureErrorCode::InvalidValue, std::string(spec.name),
          std::string(spec.name) + " is a command: it has no value to read; a set of true executes it"};
}

} // namespace polar::camera

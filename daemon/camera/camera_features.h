#pragma once
// The camera features a client may read and change at run time (an allow-list), their
// values, and the validation of a requested value against the bounds the camera reports.
// Validation is pure (no camera I/O) so it is unit-tested; the supervisor reads the
// bounds from the camera on its own thread and calls it.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace polar::camera {

using FeatureValue = std::variant<std::int64_t, double, bool, std::string>;

// Command: executed by a set of `true`; it has no value to read (TriggerSoftware).
enum class FeatureType { Integer, Float, Boolean, Enumeration, Command };

struct FeatureSpec {
  std::string_view name; // the name clients use (GenICam SFNC)
  FeatureType type;
  // Changes the image size or format: applied with acquisition stopped and the stream
  // rebuilt (cameras lock these while streaming).
  bool geometry;
  // Camera feature names tried in order (older GigE cameras use the *Abs variants).
  std::array<std::string_view, 2> camera_names;
  std::string_view unit;
  // Read-only features (DeviceTemperature) may be read; a set is refused with ReadOnly.
  bool writable = true;
};

std::span<const FeatureSpec> allowed_features();
// nullptr when `name` is not allow-listed (to read; a spec says whether it may be written).
const FeatureSpec *find_allowed_feature(std::string_view name);
// "ExposureTime, Gain, ..." for error messages: every allow-listed name, or only the writable ones.
std::string allowed_feature_names();
std::string writable_feature_names();

std::string_view feature_type_name(FeatureType type);
// Human-readable value: 12, 1500.5, true, "Mono12p".
std::string feature_value_text(const FeatureValue &value);

// What the camera accepts right now (bounds depend on other features, e.g. the largest
// Width depends on OffsetX).
struct FeatureBounds {
  std::int64_t int_min = 0, int_max = 0, int_increment = 1;
  double float_min = 0.0, float_max = 0.0;
  std::vector<std::string> entries; // enumerations: the entries that may be chosen
};

enum class FeatureErrorCode {
  UnknownFeature, // not allow-listed, or the camera does not implement it
  InvalidValue,   // wrong type or out of the camera's bounds
  Busy,           // cannot be done now (too many pending requests)
  CameraError,    // the camera refused or did not answer
  Unavailable,    // no camera connected (state Idle, Lost or Reopening), or requests are closed
  ReadOnly,       // a set of a feature that may only be read
};

struct FeatureError {
  FeatureErrorCode code = FeatureErrorCode::CameraError;
  std::string feature;
  std::string message; // names the feature, the value and what is accepted
};

template <typename T> using FeatureResult = std::variant<T, FeatureError>;

template <typename T> bool is_error(const FeatureResult<T> &r) { return std::holds_alternative<FeatureError>(r); }
template <typename T> const FeatureError &error_of(const FeatureResult<T> &r) { return std::get<FeatureError>(r); }
template <typename T> const T &value_of(const FeatureResult<T> &r) { return std::get<T>(r); }

// The value to write, converted to the feature's type (an integer is accepted for a
// float), or an InvalidValue error naming the feature, the value and the accepted range
// or entries.
// The refusal of a get that names a command (it has nothing to read).
FeatureError command_read_error(const FeatureSpec &spec);

FeatureResult<FeatureValue> validate_feature_value(const FeatureSpec &spec, const FeatureBounds &bounds,
                                                   const FeatureValue &value);

} // namespace polar::camera

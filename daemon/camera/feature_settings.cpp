#include "camera/feature_settings.h"

#include <limits>
#include <optional>

namespace polar::camera {
namespace {

bool record_real(std::optional<double> &out, const FeatureValue &value) {
  if (const auto *d = std::get_if<double>(&value))
    out = *d;
  else if (const auto *i = std::get_if<std::int64_t>(&value))
    out = double(*i);
  else
    return false;
  return true;
}

bool record_integer(std::optional<int> &out, const FeatureValue &value) {
  const auto *i = std::get_if<std::int64_t>(&value);
  if (!i || *i < std::numeric_limits<int>::min() || *i > std::numeric_limits<int>::max())
    return false;
  out = int(*i);
  return true;
}

template <typename T> bool record_as(std::optional<T> &out, const FeatureValue &value) {
  const auto *v = std::get_if<T>(&value);
  if (!v)
    return false;
  out = *v;
  return true;
}

} // namespace

bool record_feature_set(CameraConfig &config, std::string_view feature, const FeatureValue &value) {
  if (feature == "ExposureTime")
    return record_real(config.exposure_us, value);
  if (feature == "Gain")
    return record_real(config.gain_db, value);
  if (feature == "AcquisitionFrameRate")
    return record_real(config.frame_rate, value);
  if (feature == "Width")
    return record_integer(config.width, value);
  if (feature == "Height")
    return record_integer(config.height, value);
  if (feature == "OffsetX")
    return record_integer(config.offset_x, value);
  if (feature == "OffsetY")
    return record_integer(config.offset_y, value);
  if (feature == "PixelFormat")
    return record_as(config.pixel_format, value);
  if (feature == "ReverseX")
    return record_as(config.reverse_x, value);
  if (feature == "ReverseY")
    return record_as(config.reverse_y, value);
  return false;
}

} // namespace polar::camera

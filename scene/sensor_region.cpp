#include "scene/sensor_region.h"

namespace polar::scene {

Status SensorRegion::validate(int sensor_width, int sensor_height) const {
  auto range_error = [](const char *field, int value, int lo, int hi) {
    return Status::error("region " + std::string(field) + "=" + std::to_string(value) + " is outside [" +
                         std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  if (sensor_width < 1 || sensor_height < 1)
    return Status::error("sensor size " + std::to_string(sensor_width) + "x" + std::to_string(sensor_height) +
                         " is empty");
  if (width < 1 || width > sensor_width)
    return range_error("width", width, 1, sensor_width);
  if (height < 1 || height > sensor_height)
    return range_error("height", height, 1, sensor_height);
  if (offset_x < 0 || offset_x > sensor_width - width)
    return range_error("offset_x", offset_x, 0, sensor_width - width);
  if (offset_y < 0 || offset_y > sensor_height - height)
    return range_error("offset_y", offset_y, 0, sensor_height - height);
  return {};
}

std::string SensorRegion::describe() const {
  std::string s = std::to_string(width) + "x" + std::to_string(height) + "+" + std::to_string(offset_x) + "+" +
                  std::to_string(offset_y);
  if (reverse_x)
    s += " reverse_x";
  if (reverse_y)
    s += " reverse_y";
  return s;
}

} // namespace polar::scene

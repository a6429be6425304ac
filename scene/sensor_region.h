#pragma once
// The window of the sensor a camera delivers (GenICam OffsetX/OffsetY/Width/Height,
// ReverseX/ReverseY), and the mapping between delivered and sensor pixels. Scenes are
// defined on sensor pixels, so any window's ground truth is a crop of the full sensor's.
#include <string>

#include "core/mosaic_phase.h"
#include "core/status.h"

namespace polar::scene {

// Sony IMX250MZR: 2448 x 2048 pixels.
inline constexpr int kSensorWidth = 2448;
inline constexpr int kSensorHeight = 2048;

struct SensorRegion {
  int offset_x = 0;
  int offset_y = 0;
  int width = kSensorWidth;
  int height = kSensorHeight;
  // Mirroring as the camera applies it: with reverse_x the window's last sensor column is
  // delivered first.
  bool reverse_x = false;
  bool reverse_y = false;

  friend bool operator==(const SensorRegion &, const SensorRegion &) = default;

  static SensorRegion full(int sensor_width = kSensorWidth, int sensor_height = kSensorHeight) {
    return SensorRegion{0, 0, sensor_width, sensor_height};
  }

  // Sensor column/row of delivered pixel x/y.
  int sensor_x(int x) const { return reverse_x ? offset_x + width - 1 - x : offset_x + x; }
  int sensor_y(int y) const { return reverse_y ? offset_y + height - 1 - y : offset_y + y; }

  // Where the polarizer pattern sits in the delivered image.
  MosaicPhase phase() const {
    return MosaicPhase::for_region(offset_x, offset_y, width, height, reverse_x, reverse_y);
  }

  // Error unless the window is non-empty and lies inside a sensor of the given size; the
  // message names the offending field and the accepted range.
  Status validate(int sensor_width, int sensor_height) const;

  // e.g. "640x480+16+8 reverse_x"
  std::string describe() const;
};

} // namespace polar::scene

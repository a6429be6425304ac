#pragma once
// Ground truth of one delivered frame: per delivered pixel, S0, AoLP and DoLP in the units
// of scene.h, sampled at the pixel centre. `region` says which sensor pixels the planes
// show and in what order, `frame` which frame of the scene.
#include <cstdint>

#include "core/image.h"
#include "scene/sensor_region.h"

namespace polar::scene {

struct Truth {
  SensorRegion region;
  std::uint64_t frame = 0;
  ImageF s0;   // normalised radiance, >= 0
  ImageF aolp; // radians, [-pi/2, pi/2)
  ImageF dolp; // [0, 1]

  int width() const { return s0.width(); }
  int height() const { return s0.height(); }
};

} // namespace polar::scene

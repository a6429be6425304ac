#pragma once
// A dead-leaves texture: opaque discs of random grey (some filled with fine stripes)
// dropped on top of each other, radii drawn from a ~1/r^3 law, so the image has sharp
// edges at every scale, like natural scenes. Demosaicing is hardest at exactly such
// edges and stripes, which is why the test scenes use it.
#include <cstdint>

#include "core/image.h"

namespace polar::scene {

struct DeadLeavesParams {
  float min_radius_px = 3.0f;
  float max_radius_px = 160.0f;
  float discs_per_megapixel = 20000.0f;
  float striped_fraction = 0.2f; // share of discs filled with two-tone stripes
  float min_stripe_period_px = 2.2f;
  float max_stripe_period_px = 9.0f;
};

// Paints over the whole of `albedo` (its size is kept); values in [0.04, 0.96].
void paint_dead_leaves(std::uint64_t seed, const DeadLeavesParams &params, ImageF &albedo);

} // namespace polar::scene

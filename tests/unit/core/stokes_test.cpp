// The per-pixel Stokes helpers of core/stokes.h.
#include <gtest/gtest.h>

#include <cmath>

#include "core/mosaic_phase.h"
#include "core/stokes.h"

namespace polar {
namespace {

TEST(Stokes, RenderingThroughTheFourFiltersRoundTrips) {
  for (float aolp : {-1.5f, -0.3f, 0.0f, 0.7f, 1.5f}) {
    const Stokes s = stokes_from_polarization(1.4f, aolp, 0.35f);
    EXPECT_NEAR(std::hypot(s.s1, s.s2) / s.s0, 0.35f, 1e-6);
    EXPECT_NEAR(0.5 * std::atan2(s.s2, s.s1), aolp, 1e-6);
    auto through = [&](FilterAngle f) { return intensity_through_filter(s, f); };
    const Stokes back = stokes_from_intensities(through(FilterAngle::Deg0), through(FilterAngle::Deg45),
                                                through(FilterAngle::Deg90), through(FilterAngle::Deg135));
    EXPECT_NEAR(back.s0, s.s0, 1e-6);
    EXPECT_NEAR(back.s1, s.s1, 1e-6);
    EXPECT_NEAR(back.s2, s.s2, 1e-6);
    // Malus: the filter along the polarization passes the most.
    EXPECT_NEAR(intensity_through_polarizer(s, aolp), 0.5f * 1.4f * (1 + 0.35f), 1e-6);
  }
}

} // namespace
} // namespace polar

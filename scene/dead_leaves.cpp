#include "scene/dead_leaves.h"

#include <algorithm>
#include <cmath>

#include "scene/seeded_random.h"

namespace polar::scene {

void paint_dead_leaves(std::uint64_t seed, const DeadLeavesParams &params, ImageF &albedo) {
  const int w = albedo.width();
  const int h = albedo.height();
  for (float &v : albedo.span())
    v = 0.5f;
  SeededRandom rng(seed, 0x6c6561766573ULL);
  const double megapixels = double(w) * double(h) * 1e-6;
  const long count = std::max(1L, long(std::lround(params.discs_per_megapixel * megapixels)));
  // Inverse CDF of p(r) ~ r^-3 on [rmin, rmax]: r = (rmin^-2 - u (rmin^-2 - rmax^-2))^-1/2.
  const float a = 1.0f / (params.min_radius_px * params.min_radius_px);
  const float b = 1.0f / (params.max_radius_px * params.max_radius_px);
  const float margin = params.max_radius_px * 0.5f;
  for (long d = 0; d < count; ++d) {
    const float cx = rng.uniform(-margin, float(w) + margin);
    const float cy = rng.uniform(-margin, float(h) + margin);
    const float r = 1.0f / std::sqrt(a - rng.uniform() * (a - b));
    const float grey = rng.uniform(0.04f, 0.96f);
    const bool striped = rng.uniform() < params.striped_fraction;
    const float grey2 = rng.uniform(0.04f, 0.96f);
    const float period = rng.uniform(params.min_stripe_period_px, params.max_stripe_period_px);
    const float angle = rng.uniform(0.0f, 3.14159265f);
    const float ux = std::cos(angle) / period;
    const float uy = std::sin(angle) / period;

    const int y_lo = std::max(0, int(std::ceil(cy - r - 0.5f)));
    const int y_hi = std::min(h - 1, int(std::floor(cy + r - 0.5f)));
    for (int y = y_lo; y <= y_hi; ++y) {
      const float dy = float(y) + 0.5f - cy;
      const float half2 = r * r - dy * dy;
      if (half2 <= 0.0f)
        continue;
      const float half = std::sqrt(half2);
      const int x_lo = std::max(0, int(std::ceil(cx - half - 0.5f)));
      const int x_hi = std::min(w - 1, int(std::floor(cx + half - 0.5f)));
      float *row = albedo.row(y);
      for (int x = x_lo; x <= x_hi; ++x) {
        const float dx = float(x) + 0.5f - cx;
        if (dx * dx + dy * dy >= r * r)
          continue;
        float v = grey;
        if (striped) {
          const float phase = dx * ux + dy * uy;
          v = (long(std::floor(phase)) & 1) ? grey : grey2;
        }
        row[x] = v;
      }
    }
  }
}

} // namespace polar::scene
